// Phong reflection, shared by phong.vert (Gouraud) and phong.frag (per fragment).
//
//   I = k_a i_a + sum_lights k_d i_d max(N.L, 0) + k_s i_s max(R.V, 0)^alpha
//
// N, L (to the light), V (to the viewer) and R = 2 (N.L) N - L are unit vectors pointing away
// from the surface. The specular term is zero where N.L <= 0, and 0^0 = 1. The light sums are
// accumulated without k_d and k_s, which are applied once per fragment (a texture or vertex
// colour modulates k_d there).
#ifndef PHONG_LIGHTING_GLSL
#define PHONG_LIGHTING_GLSL

#ifndef NUM_DIRECTIONAL_LIGHTS
#define NUM_DIRECTIONAL_LIGHTS 1
#endif
#ifndef NUM_POINT_LIGHTS
#define NUM_POINT_LIGHTS 0
#endif
#ifndef USE_DIFFUSE
#define USE_DIFFUSE 1
#endif
#ifndef USE_SPECULAR
#define USE_SPECULAR 1
#endif
// Blinn's lobe max(N.H, 0)^alpha', H = normalize(L + V), instead of Phong's; the CPU gives
// u_shininess the exponent of the same highlight width (phongview/model/lobes.py).
#ifndef SPECULAR_BLINN
#define SPECULAR_BLINN 0
#endif
// alpha = 0: the lobe's power is 0^0 = 1 everywhere (GLSL leaves pow(0, 0) undefined), a
// variant of its own so that other exponents pay for no test.
#ifndef SHININESS_ZERO
#define SHININESS_ZERO 0
#endif

struct DirectionalLight {
    vec4 to_light;  // xyz = L = -normalize(direction)
    vec4 diffuse;   // rgb = i_d (k_d i_d with PREMULTIPLIED_LIGHTS)
    vec4 specular;  // rgb = i_s (k_s i_s with PREMULTIPLIED_LIGHTS)
};

struct PointLight {
    vec4 position;  // xyz, in the renderer's recentred world space
    vec4 diffuse;
    vec4 specular;
};

layout(std140) uniform Lights {
#if NUM_DIRECTIONAL_LIGHTS > 0
    DirectionalLight u_directional[NUM_DIRECTIONAL_LIGHTS];
#endif
#if NUM_POINT_LIGHTS > 0
    PointLight u_point[NUM_POINT_LIGHTS];
#endif
    vec4 u_lights_end;  // keeps the block non-empty with no lights
};

uniform float u_shininess;  // alpha

struct LightSum {
    vec3 diffuse;   // sum of i_d max(N.L, 0)
    vec3 specular;  // sum of i_s max(R.V, 0)^alpha over lights with N.L > 0
};

float phong_power(float r_dot_v, float alpha) {
    // r_dot_v is clamped at 0, and pow(0, alpha > 0) is 0.
#if SHININESS_ZERO
    return 1.0;
#else
    return pow(r_dot_v, alpha);
#endif
}

void add_light(inout LightSum sum, vec3 N, vec3 L, vec3 V, vec3 i_d, vec3 i_s) {
    float n_dot_l = dot(N, L);
    if (n_dot_l <= 0.0) return;
#if USE_DIFFUSE
    sum.diffuse += i_d * n_dot_l;
#endif
#if USE_SPECULAR
#if SPECULAR_BLINN
    vec3 h = L + V;
    float h2 = dot(h, h);  // zero where the light is exactly behind the viewer
    float n_dot_h = h2 > 0.0 ? max(dot(N, h) * inversesqrt(h2), 0.0) : 0.0;
    sum.specular += i_s * phong_power(n_dot_h, u_shininess);
#else
    vec3 R = 2.0 * n_dot_l * N - L;
    float r_dot_v = max(dot(R, V), 0.0);
    sum.specular += i_s * phong_power(r_dot_v, u_shininess);
#endif
#endif
}

LightSum sum_lights(vec3 P, vec3 N, vec3 V) {
    LightSum sum = LightSum(vec3(0.0), vec3(0.0));
#if NUM_DIRECTIONAL_LIGHTS > 0
    for (int i = 0; i < NUM_DIRECTIONAL_LIGHTS; ++i) {
        DirectionalLight light = u_directional[i];
        add_light(sum, N, light.to_light.xyz, V, light.diffuse.rgb, light.specular.rgb);
    }
#endif
#if NUM_POINT_LIGHTS > 0
    for (int i = 0; i < NUM_POINT_LIGHTS; ++i) {
        PointLight light = u_point[i];
        vec3 to_light = light.position.xyz - P;
        float d2 = dot(to_light, to_light);
        if (d2 > 0.0)  // a light exactly at P has no direction: it adds nothing
            add_light(sum, N, to_light * inversesqrt(d2), V, light.diffuse.rgb, light.specular.rgb);
    }
#endif
    return sum;
}

#endif  // PHONG_LIGHTING_GLSL
