#ifndef COLOR_GLSL
#define COLOR_GLSL
// The sRGB transfer function (IEC 61966-2-1), for linear values in [0, 1].
// Above the linear toe, 1.055 c^(1/2.4) - 0.055 is a degree-5 minimax polynomial in
// q = c^(1/4) (two square roots): at most 0.0017 of an 8-bit level from the exact curve
// (the float32 pow it replaces is no more exact at that scale), about 1 pixel value in 1,000
// rounds to the neighbouring level, and it costs a fraction of three pow()s, which took 6%
// of a 4x MSAA frame.
vec3 linear_to_srgb(vec3 c) {
    vec3 q = sqrt(sqrt(max(c, vec3(0.0031308))));
    vec3 high = -0.06134083 + q * (0.16203301 + q * (1.25537672 + q * (-0.57743065
                + q * (0.28948779 + q * -0.06813263))));
    return mix(high, c * 12.92, lessThanEqual(c, vec3(0.0031308)));
}
#endif
