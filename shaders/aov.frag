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
// ALPHA_MASK: a cut-out's texels below the cutoff are no surface, as phong.frag cuts them.
#ifndef ALPHA_MASK
#define ALPHA_MASK 0
#endif
#ifndef TEXTURE_ALPHA
#define TEXTURE_ALPHA 0
#endif
#ifndef VERTEX_ALPHA
#define VERTEX_ALPHA 0
#endif
#if ALPHA_MASK
uniform float u_opacity;
uniform float u_alpha_cutoff;
#endif
#if ALPHA_MASK && TEXTURE_ALPHA
uniform sampler2D u_diffuse_map;
in vec2 v_uv;
#endif
#if ALPHA_MASK && VERTEX_ALPHA
in float v_alpha;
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
#if ALPHA_MASK
    float a = u_opacity;
#if TEXTURE_ALPHA
    a *= texture(u_diffuse_map, v_uv).a;
#endif
#if VERTEX_ALPHA
    a *= v_alpha;
#endif
    if (a < u_alpha_cutoff) discard;
#endif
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
