/*
 * A slide projector: stripes cast along the projector's z axis, as RenderMan scenes
 * did with a coordinate system the scene named (RiCoordinateSystem "projector").
 * RISpec 3.2 section 15.1: transform(tospace, P) takes P from "current" to tospace.
 */
surface projector(float freq = 4; color stripe = color(1, 0.2, 0.1)) {
    point Pp = transform("projector", P);  // expect: W3015
    float ss = mod(xcomp(Pp) * freq, 1);
    float edge = step(0.5, ss) * step(0, zcomp(Pp));  /* only in front of the projector */
    normal Np = ntransform("projector", normalize(N));
    Ci = mix(Cs, stripe, edge) * (0.5 + 0.5 * abs(zcomp(Np)));
    Oi = 1;
}
