#version 330 core
// Dataset outputs (AOVs) from the same geometry as the Phong pass: the normal the shading
// uses and the camera-space depth. Positions and normals are in the renderer's recentred
// space. FLAT: the triangle's own plane normal (aov.frag), as flat shading lights it.
#ifndef FLAT
#define FLAT 0
#endif
#ifndef CLIP_PLANE
#define CLIP_PLANE 0
#endif
#ifndef POINTS
#define POINTS 0
#endif
#ifndef ALPHA_MASK
#define ALPHA_MASK 0
#endif
#ifndef TEXTURE_ALPHA
#define TEXTURE_ALPHA 0
#endif
#ifndef VERTEX_ALPHA
#define VERTEX_ALPHA 0
#endif
uniform mat4 u_clip_from_world;
#if ALPHA_MASK && TEXTURE_ALPHA
in vec2 a_uv;
out vec2 v_uv;
#endif
#if ALPHA_MASK && VERTEX_ALPHA
in float a_alpha;
out float v_alpha;
#endif
#if POINTS
uniform vec3 u_point_size;  // as phong.vert's
#endif
uniform mat4 u_view_from_world;  // to camera space, in the mesh's own units
in vec3 a_position;
in vec3 a_normal;
out vec3 v_normal;
out float v_depth;
#if FLAT || CLIP_PLANE || POINTS
out vec3 v_position;
#endif

void main() {
    gl_Position = u_clip_from_world * vec4(a_position, 1.0);
#if ALPHA_MASK && TEXTURE_ALPHA
    v_uv = a_uv;
#endif
#if ALPHA_MASK && VERTEX_ALPHA
    v_alpha = a_alpha;
#endif
#if POINTS
    gl_PointSize = max(u_point_size.x + u_point_size.y / gl_Position.w, u_point_size.z);
#endif
    v_normal = a_normal;
    v_depth = -(u_view_from_world * vec4(a_position, 1.0)).z;  // distance along the view axis
#if FLAT || CLIP_PLANE || POINTS
    v_position = a_position;
#endif
}
