// The geometry map (src/scene/geometry.rs), baked from the mesh over its UV layout:
// red = the inward thickness (the body's thickness under the point along -N, ray-cast),
// square-root encoded up to THICKNESS_MAX_MM; green = the openness (the share of the
// hemisphere that no part of the mesh closes within 20 mm; low in creases and cavities).
#ifndef DERMIS_GEOMETRY_GLSL
#define DERMIS_GEOMETRY_GLSL

// Inward thickness, mm (scene::geometry::decode_thickness).
float geometry_thickness_mm(vec4 g) {
    return g.r * g.r * THICKNESS_MAX_MM;
}

// The thickness transmittance attenuates by (scene::geometry::body_thickness_mm), from the
// shadow map's chord toward the light, `wrap` = clamp(-N.L) and the inward thickness t.
// d'Eon's T(d) is the profile integrated over a uniformly lit plane at distance d, so a
// part lit on its far side (irradiance wrap there) passes T(t): its own thickness, not the
// chord, which is t / wrap through the part alone. A chord well past that crosses
// something else first (the head behind an ear): the chord. And never below t: near the
// terminator the chord leaves through the same surface, however thick the body is.
float body_thickness_mm(float chord_mm, float wrap, vec4 g) {
    float t = geometry_thickness_mm(g);
    float own = t / max(wrap, BODY_MIN_WRAP);
    return mix(t, max(chord_mm, t), smoothstep(own * BODY_OWN_CHORD.x, own * BODY_OWN_CHORD.y, chord_mm));
}

// The rim light's weight: 0 in creases and cavities, where no light from behind can graze
// the surface, 1 on open skin (the silhouette's thin layer and its vellus hair).
float rim_openness(vec4 g) {
    return smoothstep(RIM_OPENNESS_LO, RIM_OPENNESS_HI, g.g);
}

#endif
