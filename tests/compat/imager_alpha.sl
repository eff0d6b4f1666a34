// Case 3 (W3010): the background imager of RenderMan's distributions sets alpha.
imager imager_alpha(color bgcolor = 1)
{
    Ci += (1 - alpha) * bgcolor;
    Oi = 1;
    alpha = 1;  // expect: W3010
}
