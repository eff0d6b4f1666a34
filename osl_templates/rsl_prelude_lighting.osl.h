// rsl_prelude_lighting.osl.h -- OSL helpers of the light loops, derivatives and
// shadow rays that the writer emits (osl/lightloop.py, osl/calls.py). Same format
// as rsl_prelude.osl.h (see its header): one block per helper, emitted on demand.

// @helper rsl_incone
// RSL's cone test of illuminance, illuminate and solar: 1 when L lies within
// angle of axis (an angle of PI or more admits every direction); a zero L or
// axis is outside. 1e-6 of slack keeps a light exactly on the cone's edge in.
// sqrt(dot(v, v)), not length(v): the same value (but below 1e-19, where length
// rescales), and OSL's JIT compiles length's rescaling code on every render
// (measured: ~3.5 ms of CPU per render, docs/cycles.md).
int rsl_incone(vector L, vector axis, float angle)
{
    int inside = 1;  // one exit, so that OSL's optimizer folds a constant angle
    if (angle < M_PI) {
        float len = sqrt(dot(L, L)) * sqrt(dot(axis, axis));
        inside = len > 0 && dot(L, axis) >= (cos(angle) - 1e-6) * len;
    }
    return inside;
}

// @helper rsl_dPduv
// RSL dPdu / dPdv from the screen derivatives of P and of the UV map.
vector rsl_dPduv(point p, point uv, int which)
{
    // dP/du (which 0) or dP/dv (1): solves [Dx(P) Dy(P)] = [dPdu dPdv] J,
    // J the screen derivatives of the UV map (exact on a triangle)
    float dxu = Dx(uv[0]), dyu = Dy(uv[0]), dxv = Dx(uv[1]), dyv = Dy(uv[1]);
    float det = dxu * dyv - dyu * dxv;
    vector d = 0;  // one exit, so that OSL's optimizer drops the branch a constant which skips
    if (det != 0) {
        if (which == 0)
            d = (Dx(p) * dyv - Dy(p) * dxv) / det;
        else
            d = (Dy(p) * dxu - Dx(p) * dyu) / det;
    }
    return d;
}

// @helper rsl_Du
// RSL Du(x): the derivative of x along the surface parameter u, solved from
// the screen derivatives of x, u and v (exact on a triangle mesh); 0 where u,v
// have no derivatives.
float rsl_Du(float x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dx(x) * dyv - Dy(x) * dxv) / det : float(0);
}
color rsl_Du(color x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dx(x) * dyv - Dy(x) * dxv) / det : color(0);
}
point rsl_Du(point x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dx(x) * dyv - Dy(x) * dxv) / det : point(0);
}
vector rsl_Du(vector x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dx(x) * dyv - Dy(x) * dxv) / det : vector(0);
}

// @helper rsl_Dv
// RSL Dv(x): as rsl_Du, along v.
float rsl_Dv(float x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dy(x) * dxu - Dx(x) * dyu) / det : float(0);
}
color rsl_Dv(color x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dy(x) * dxu - Dx(x) * dyu) / det : color(0);
}
point rsl_Dv(point x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dy(x) * dxu - Dx(x) * dyu) / det : point(0);
}
vector rsl_Dv(vector x, float u, float v)
{
    float dxu = Dx(u), dyu = Dy(u), dxv = Dx(v), dyv = Dy(v);
    float det = dxu * dyv - dyu * dxv;
    return det != 0 ? (Dy(x) * dxu - Dx(x) * dyu) / det : vector(0);
}

// @helper rsl_unshadowed
// RSL shadows of a rig light (the rig's `shadows = true`): a traced ray.
float rsl_unshadowed(point Ps, vector L, float dist)
{
    // 1 when nothing blocks the way from Ps toward the light; mindist
    // keeps the ray from hitting the surface it starts on
    float eps = 1e-4 * (1 + length(Ps));
    if (dist > 0) return trace(Ps, normalize(L), "mindist", eps,
                               "maxdist", dist - eps) ? 0 : 1;
    return trace(Ps, normalize(L), "mindist", eps) ? 0 : 1;
}
