#version 330 core
// Per-fragment Phong (SHADING_PHONG), per-vertex Gouraud (SHADING_GOURAUD) or faceted
// (SHADING_FLAT: the triangle's own plane normal, from screen-space derivatives).
#ifndef SHADING_PHONG
#define SHADING_PHONG 1
#endif
#ifndef SHADING_GOURAUD
#define SHADING_GOURAUD 0
#endif
#ifndef SHADING_FLAT
#define SHADING_FLAT 0
#endif
#ifndef USE_AMBIENT
#define USE_AMBIENT 1
#endif
#ifndef USE_TEXTURE
#define USE_TEXTURE 0
#endif
#ifndef USE_VERTEX_COLOR
#define USE_VERTEX_COLOR 0
#endif
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 1
#endif
#ifndef CLAMP_OUTPUT
#define CLAMP_OUTPUT 1
#endif
#ifndef AOV_OUTPUT
#define AOV_OUTPUT 0
#endif
// The aids (model/aids.py defines both): the triangles' edges mixed in by their coverage,
// and a section plane whose cut shows the back faces flat in the cap colour.
#ifndef EDGES
#define EDGES 0
#endif
#ifndef CLIP_PLANE
#define CLIP_PLANE 0
#endif
// POINTS: round points, lit by this program: with the file's normal (POINT_NORMALS), or as
// spheres (the normal from the point's disc, facing the viewer).
#ifndef POINTS
#define POINTS 0
#endif
#ifndef POINT_NORMALS
#define POINT_NORMALS 0
#endif
// Transparency (model.reference defines it; gl.transparency draws it): the fragment's alpha
// is the opacity, times the texture's alpha (TEXTURE_ALPHA) and the vertex colours'
// (VERTEX_ALPHA). ALPHA_MASK cuts out below the cutoff; ALPHA_BLEND surfaces are drawn in
// TRANSPARENCY_PASS 1 (a depth-peeling layer: premultiplied linear colour, the fragments in
// front of the opaque layer and behind the last layer peeled), 2 (weighted blended: the
// weighted premultiplied sum) or 3 (weighted blended: the revealage's factor).
#ifndef ALPHA_MASK
#define ALPHA_MASK 0
#endif
#ifndef ALPHA_BLEND
#define ALPHA_BLEND 0
#endif
#ifndef TEXTURE_ALPHA
#define TEXTURE_ALPHA 0
#endif
#ifndef VERTEX_ALPHA
#define VERTEX_ALPHA 0
#endif
#ifndef TRANSPARENCY_PASS
#define TRANSPARENCY_PASS 0
#endif
#ifndef PREMULTIPLIED_LIGHTS
#define PREMULTIPLIED_LIGHTS 0
#endif
#ifndef CORNER_ROW
#define CORNER_ROW 4096
#endif

#include "phong_lighting.glsl"
#include "color.glsl"

uniform vec3 u_eye;           // camera position
uniform vec3 u_ambient_term;  // k_a * i_a, exact from the CPU
uniform vec3 u_diffuse;       // k_d
uniform vec3 u_specular;      // k_s

in vec3 v_position;
#if !SHADING_FLAT
in vec3 v_normal;
#endif
#if USE_TEXTURE
in vec2 v_uv;
uniform sampler2D u_diffuse_map;  // sRGB texture: sampled as linear
#endif
#if USE_VERTEX_COLOR
in vec3 v_color;
#endif
#if SHADING_GOURAUD
in vec3 v_diffuse_sum;
in vec3 v_specular_sum;
#if TWO_SIDED
in vec3 v_back_diffuse_sum;
in vec3 v_back_specular_sum;
#endif
#endif

#if EDGES
// Three texels a triangle in draw order: a corner's render-space position, and in w 1 where
// the edge from it to the next corner is drawn. gl_PrimitiveID counts from each draw's
// first triangle, u_first_triangle.
uniform sampler2D u_corners;
uniform int u_first_triangle;
uniform mat4 u_clip_from_world;
uniform vec2 u_target_size;
uniform float u_edge_width;  // pixels
uniform vec3 u_edge_color;   // linear, 0..1
#endif
#if ALPHA_MASK || ALPHA_BLEND
uniform float u_opacity;
#endif
#if ALPHA_MASK
uniform float u_alpha_cutoff;
#endif
#if VERTEX_ALPHA
in float v_alpha;
#endif
#if TRANSPARENCY_PASS >= 1
uniform sampler2D u_opaque_depth;  // the opaque layer's depth: nothing behind it is seen
#endif
#if TRANSPARENCY_PASS == 1
// The last layer peeled: only what is behind it is next. Its depth as the layer wrote it
// (f_peeled, float32), not as the depth buffer rounds it (24 bits: a fragment would find
// itself behind its own rounded depth and be peeled again).
uniform sampler2D u_peeled_depth;
layout(location = 1) out vec4 f_peeled;
#endif
#if POINTS
uniform mat3 u_world_from_view;  // the camera's right, up and back, in render space
#endif
#if CLIP_PLANE
uniform vec4 u_clip_plane;   // in render space: phong.vert clipped where dot(it, P) < 0
uniform vec3 u_cap_color;    // linear, 0..1: the cap's k_a and k_d (its k_s is 0)
uniform vec3 u_ambient_light;  // i_a
#endif

layout(location = 0) out vec4 f_color;
#if AOV_OUTPUT
// Beside the colour, aov.frag's outputs from the same draw: rgb the world-space unit normal
// the shading uses (flipped on back faces when TWO_SIDED), a the camera-space depth.
layout(location = 1) out vec4 f_aov;
uniform vec4 u_depth_from_render;  // -(view_from_render's third row): depth = dot(it, P)
#endif

#if POINTS
vec2 point_disc() {
    vec2 q = vec2(2.0 * gl_PointCoord.x - 1.0, 1.0 - 2.0 * gl_PointCoord.y);  // y up
    if (dot(q, q) > 1.0) discard;  // round points
    return q;
}
#endif

vec3 surface_normal() {
#if POINTS
    vec2 q = point_disc();
    vec3 sphere = normalize(u_world_from_view * vec3(q, sqrt(max(1.0 - dot(q, q), 0.0))));
#if POINT_NORMALS
    if (dot(v_normal, v_normal) > 1e-12) {  // a point the file gave no normal: the sphere's
        vec3 n = normalize(v_normal);
        return dot(n, u_eye - v_position) < 0.0 ? -n : n;  // lit on the side that is seen
    }
#endif
    return sphere;
#endif
#if SHADING_FLAT
    // Faces the viewer; flipped on back faces so that it is the winding's normal.
    vec3 N = normalize(cross(dFdx(v_position), dFdy(v_position)));
    if (!gl_FrontFacing) N = -N;
#else
    vec3 N = normalize(v_normal);
#endif
#if TWO_SIDED
    if (!gl_FrontFacing) N = -N;  // back faces lit with the flipped normal
#endif
    return N;
}

LightSum lighting() {
#if SHADING_GOURAUD
#if TWO_SIDED
    if (!gl_FrontFacing) return LightSum(v_back_diffuse_sum, v_back_specular_sum);
#endif
    return LightSum(v_diffuse_sum, v_specular_sum);
#else
    vec3 V = normalize(u_eye - v_position);
    return sum_lights(v_position, surface_normal(), V);
#endif
}

#if EDGES
float edge_distance() {
    // To each drawn edge's line through the corners' homogeneous window coordinates (no
    // division by w: corners behind the camera need no clipping).
    int first = 3 * (gl_PrimitiveID + u_first_triangle);
    vec3 h[3];
    float drawn[3];
    for (int k = 0; k < 3; ++k) {
        int i = first + k;
        vec4 corner = texelFetch(u_corners, ivec2(i % CORNER_ROW, i / CORNER_ROW), 0);
        vec4 c = u_clip_from_world * vec4(corner.xyz, 1.0);
        h[k] = vec3((c.x + c.w) * 0.5 * u_target_size.x, (c.y + c.w) * 0.5 * u_target_size.y,
                    c.w);
        drawn[k] = corner.w;
    }
    vec3 p = vec3(gl_FragCoord.xy, 1.0);
    float d = 1e30;
    for (int k = 0; k < 3; ++k) {
        vec3 line = cross(h[k], h[(k + 1) % 3]);
        float norm2 = dot(line.xy, line.xy);
        if (drawn[k] > 0.5 && norm2 > 0.0) d = min(d, abs(dot(line, p)) * inversesqrt(norm2));
    }
    return d;
}
#endif

#if ALPHA_MASK || ALPHA_BLEND
float surface_alpha() {
    float a = u_opacity;
#if TEXTURE_ALPHA
    a *= texture(u_diffuse_map, v_uv).a;
#endif
#if VERTEX_ALPHA
    a *= v_alpha;
#endif
    return a;
}
#endif

vec3 shaded() {
    // The surface's own colour (texture, vertex colours) modulates k_a as well as k_d, so
    // that the unlit side of a textured model shows its texture (three.js's Phong does too).
    vec3 albedo = vec3(1.0);
#if USE_TEXTURE
    albedo *= texture(u_diffuse_map, v_uv).rgb;
#endif
#if USE_VERTEX_COLOR
    albedo *= v_color;
#endif
    vec3 k_d = u_diffuse * albedo;
    LightSum sum = lighting();
    vec3 color = vec3(0.0);
#if USE_AMBIENT
    color += u_ambient_term * albedo;
#endif
#if USE_DIFFUSE && PREMULTIPLIED_LIGHTS
    color += albedo * sum.diffuse;  // the block's colours are k_d i_d and k_s i_s
#elif USE_DIFFUSE
    color += k_d * sum.diffuse;
#endif
#if USE_SPECULAR && PREMULTIPLIED_LIGHTS
    color += sum.specular;
#elif USE_SPECULAR
    color += u_specular * sum.specular;
#endif
#if CLAMP_OUTPUT
    color = clamp(color, 0.0, 1.0);  // after the sum, so HDR lights saturate correctly
#endif
    return color;
}

#if CLIP_PLANE
vec3 cap_shaded() {
    // The cap: the plane itself where the view ray meets it, facing the cut-away side
    // (N = -n), matte, lit as any surface is.
    vec3 to_fragment = v_position - u_eye;
    float t = -dot(u_clip_plane, vec4(u_eye, 1.0)) / dot(u_clip_plane.xyz, to_fragment);
    vec3 P = u_eye + t * to_fragment;
    vec3 N = -normalize(u_clip_plane.xyz);
    LightSum sum = sum_lights(P, N, normalize(u_eye - P));
    return clamp(u_cap_color * (u_ambient_light + sum.diffuse), 0.0, 1.0);
}
#endif

void main() {
#if ALPHA_MASK
    if (surface_alpha() < u_alpha_cutoff) discard;  // a cut-out: no surface here
#endif
#if TRANSPARENCY_PASS >= 1
    ivec2 texel = ivec2(gl_FragCoord.xy);
    if (gl_FragCoord.z >= texelFetch(u_opaque_depth, texel, 0).r) discard;
#endif
#if TRANSPARENCY_PASS == 1
    if (gl_FragCoord.z <= texelFetch(u_peeled_depth, texel, 0).r) discard;
#endif
#if CLIP_PLANE && !ALPHA_BLEND
    // The cut-away side was clipped in phong.vert (gl_ClipDistance): a back face here is
    // the cut's inside. (A blended surface's back faces are layers as they are.)
    vec3 color = gl_FrontFacing ? shaded() : cap_shaded();
#else
    vec3 color = shaded();
#endif
#if EDGES
#if CLIP_PLANE && !ALPHA_BLEND
    if (gl_FrontFacing)
#endif
    color = mix(color, u_edge_color, clamp(0.5 * u_edge_width + 0.5 - edge_distance(), 0.0, 1.0));
#endif
#if ALPHA_BLEND && TRANSPARENCY_PASS == 1
    float a = surface_alpha();
    f_color = vec4(color * a, a);  // premultiplied, linear: a layer of the peel
    f_peeled = vec4(gl_FragCoord.z);
#elif ALPHA_BLEND && TRANSPARENCY_PASS == 2
    float a = surface_alpha();
    // McGuire and Bavoil's weight (JCGT 2013, eq. 10's form in window depth): nearer
    // layers count for more, so the estimate leans towards what is in front.
    float w = a * clamp(3e3 * pow(1.0 - gl_FragCoord.z, 3.0), 1e-2, 3e3);
    f_color = vec4(color * a, a) * w;
#elif ALPHA_BLEND && TRANSPARENCY_PASS == 3
    f_color = vec4(surface_alpha());  // the revealage: the target's times (1 - a)
#else
#if OUTPUT_SRGB
    color = linear_to_srgb(color);
#endif
    f_color = vec4(color, 1.0);
#endif
#if AOV_OUTPUT && (POINTS || !SHADING_FLAT)
#if POINTS
    vec3 aov_normal = surface_normal();
#else
    vec3 aov_normal = normalize(v_normal);
#if TWO_SIDED
    if (!gl_FrontFacing) aov_normal = -aov_normal;
#endif
#endif
    f_aov = vec4(aov_normal, dot(u_depth_from_render, vec4(v_position, 1.0)));
#endif
}
