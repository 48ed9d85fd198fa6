#version 330 core
// rgb: the world-space unit normal the shading uses (flipped towards the viewer on back faces
// when TWO_SIDED); a: the camera-space depth. Written to a float32 target cleared to
// (0, 0, 0, +inf). FLAT: the triangle's plane normal in its winding's direction, from
// screen-space derivatives, as phong.frag's flat shading takes it.
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
#ifndef FLAT
#define FLAT 0
#endif
#ifndef CLIP_PLANE
#define CLIP_PLANE 0
#endif
// POINTS: a point's round disc, its normal as phong.frag lights it (the sphere's, or the
// file's, towards the viewer), its depth the point's centre's.
#ifndef POINTS
#define POINTS 0
#endif
#ifndef POINT_NORMALS
#define POINT_NORMALS 0
#endif
#if POINTS
uniform mat3 u_world_from_view;
#endif
#if POINTS && POINT_NORMALS
uniform vec3 u_eye;
#endif
in vec3 v_normal;
in float v_depth;
#if FLAT || CLIP_PLANE || POINTS
in vec3 v_position;
#endif
#if CLIP_PLANE
uniform vec4 u_clip_plane;  // as phong.frag's: the side cut away is no surface
#endif
out vec4 f_aov;

void main() {
#if CLIP_PLANE
    if (dot(u_clip_plane, vec4(v_position, 1.0)) < 0.0) discard;  // (points included)
#endif
#if POINTS
    vec2 q = vec2(2.0 * gl_PointCoord.x - 1.0, 1.0 - 2.0 * gl_PointCoord.y);
    if (dot(q, q) > 1.0) discard;
    vec3 n = normalize(u_world_from_view * vec3(q, sqrt(max(1.0 - dot(q, q), 0.0))));
#if POINT_NORMALS
    if (dot(v_normal, v_normal) > 1e-12) {  // as phong.frag: the sphere's where none given
        n = normalize(v_normal);
        if (dot(n, u_eye - v_position) < 0.0) n = -n;
    }
#endif
    f_aov = vec4(n, v_depth);
    return;
#endif
#if FLAT
    vec3 N = normalize(cross(dFdx(v_position), dFdy(v_position)));
    if (!gl_FrontFacing) N = -N;  // the winding's normal
#else
    vec3 N = normalize(v_normal);
#endif
#if TWO_SIDED
    if (!gl_FrontFacing) N = -N;
#endif
    f_aov = vec4(N, v_depth);
}
