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
in vec3 v_normal;
in float v_depth;
#if FLAT || CLIP_PLANE
in vec3 v_position;
#endif
#if CLIP_PLANE
uniform vec4 u_clip_plane;  // as phong.frag's: the side cut away is no surface
#endif
out vec4 f_aov;

void main() {
#if CLIP_PLANE
    if (dot(u_clip_plane, vec4(v_position, 1.0)) < 0.0) discard;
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
