#version 330 core
// Positions and normals arrive in the renderer's recentred world space (world minus the mesh
// centre, divided by its radius: a uniform scale, so normals and angles are unchanged).
#ifndef SHADING_GOURAUD
#define SHADING_GOURAUD 0
#endif
#ifndef SHADING_FLAT
#define SHADING_FLAT 0
#endif
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
#ifndef USE_TEXTURE
#define USE_TEXTURE 0
#endif
#ifndef USE_VERTEX_COLOR
#define USE_VERTEX_COLOR 0
#endif

#ifndef POINTS
#define POINTS 0
#endif
#ifndef CLIP_PLANE
#define CLIP_PLANE 0
#endif

uniform mat4 u_clip_from_world;
#if CLIP_PLANE
// The section plane, in render space: the GL clips the triangles at it before they are
// rasterised (no fragment of the cut-away side is shaded, and the depth test stays early).
uniform vec4 u_clip_plane;
#endif
#if POINTS
// A point's diameter in pixels: x + y / w (x a fixed size, y its sphere's at w = 1), and at
// least z.
uniform vec3 u_point_size;  // (fixed, sphere's at w = 1, the least)
#endif

in vec3 a_position;
out vec3 v_position;

#if !SHADING_FLAT
in vec3 a_normal;
out vec3 v_normal;
#endif
#if USE_TEXTURE
in vec2 a_uv;
out vec2 v_uv;
#endif
#if USE_VERTEX_COLOR
in vec3 a_color;
out vec3 v_color;
#endif
#ifndef VERTEX_ALPHA
#define VERTEX_ALPHA 0
#endif
#if VERTEX_ALPHA
in float a_alpha;
out float v_alpha;
#endif

#if SHADING_GOURAUD
#include "phong_lighting.glsl"
uniform vec3 u_eye;
out vec3 v_diffuse_sum;
out vec3 v_specular_sum;
#if TWO_SIDED
out vec3 v_back_diffuse_sum;
out vec3 v_back_specular_sum;
#endif
#endif

void main() {
    gl_Position = u_clip_from_world * vec4(a_position, 1.0);
    v_position = a_position;
#if CLIP_PLANE
    gl_ClipDistance[0] = dot(u_clip_plane, vec4(a_position, 1.0));
#endif
#if POINTS
    gl_PointSize = max(u_point_size.x + u_point_size.y / gl_Position.w, u_point_size.z);
#endif
#if !SHADING_FLAT
    v_normal = a_normal;
#endif
#if USE_TEXTURE
    v_uv = a_uv;
#endif
#if USE_VERTEX_COLOR
    v_color = a_color;
#endif
#if VERTEX_ALPHA
    v_alpha = a_alpha;
#endif
#if SHADING_GOURAUD
    vec3 N = normalize(a_normal);
    vec3 V = normalize(u_eye - a_position);
    LightSum front = sum_lights(a_position, N, V);
    v_diffuse_sum = front.diffuse;
    v_specular_sum = front.specular;
#if TWO_SIDED
    LightSum back = sum_lights(a_position, -N, V);
    v_back_diffuse_sum = back.diffuse;
    v_back_specular_sum = back.specular;
#endif
#endif
}
