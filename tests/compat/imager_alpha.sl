// Case 3: the background imager of RenderMan's distributions sets alpha (plain RSL now:
// alpha is an imager's writable global, and the reference runs imagers).
imager imager_alpha(color bgcolor = 1)
{
    Ci += (1 - alpha) * bgcolor;
    Oi = 1;
    alpha = 1;
}
