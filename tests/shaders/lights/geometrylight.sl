// A RenderMan area light written over its own geometry: illuminate at the light's P.
light geometrylight(float intensity = 1; color lightcolor = 1)
{
    illuminate(P)
        Cl = intensity * lightcolor / (L . L);
}
