#ifndef COLOR_GLSL
#define COLOR_GLSL
// The sRGB transfer function (IEC 61966-2-1), for linear values in [0, 1].
vec3 linear_to_srgb(vec3 c) {
    vec3 low = c * 12.92;
    vec3 high = 1.055 * pow(max(c, vec3(0.0031308)), vec3(1.0 / 2.4)) - 0.055;
    return mix(high, low, lessThanEqual(c, vec3(0.0031308)));
}
#endif
