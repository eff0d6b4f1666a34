// rsl_prelude_messages.osl.h -- OSL helpers behind attribute(), option() and
// rendererinfo() (osl/messages.py; the answers are rsl_bridge/messages.py's). Same
// format as rsl_prelude.osl.h (see its header): one block per helper, emitted on demand.

// @helper rsl_raster_size
// The render's size in pixels: Cycles' raster space spans the image, so NDC (1, 1)
// is raster (width, height). (getattribute("camera:resolution") answers 0 in Cycles.)
point rsl_raster_size()
{
    return transform("NDC", "raster", point(1, 1, 0));
}

// @helper rsl_clip_planes
// The camera's near and far clipping distances: camera z of screen z 0 and 1 (as
// rsl_depth finds them; Cycles answers no "camera:clip_near"/"camera:clip_far").
void rsl_clip_planes(output float cn, output float cf)
{
    cn = 0.0;
    cf = 1.0;
    if (!(getattribute("camera:clip_near", cn) && getattribute("camera:clip_far", cf))) {
        point pn = transform("screen", "camera", point(0, 0, 0));
        point pf = transform("screen", "camera", point(0, 0, 1));
        cn = pn[2];
        cf = pf[2];
    }
}
