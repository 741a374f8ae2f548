// Shared by the mpscave shaders (pasted in where a shader says #include "common.glsl").
// Everything is in linear light; present.frag encodes to sRGB at the end.

uniform vec3 uSunDirection;  // towards the sun, unit
uniform vec3 uUp;            // world up, unit

const vec3 kSunColour = vec3(1.0, 0.93, 0.82) * 2.6;

// A clear sky: horizon to zenith gradient, darker ground below the horizon, a sun disc and its glow.
vec3 skyColour(vec3 direction) {
  vec3 d = normalize(direction);
  float h = dot(d, uUp);
  vec3 horizon = vec3(0.62, 0.74, 0.86);
  vec3 zenith = vec3(0.10, 0.26, 0.62);
  vec3 below = vec3(0.20, 0.19, 0.17);
  vec3 c = h >= 0.0 ? mix(horizon, zenith, pow(h, 0.55)) : mix(horizon, below, pow(-h, 0.35));
  float s = max(dot(d, uSunDirection), 0.0);
  c += kSunColour * (pow(s, 1200.0) * 6.0 + pow(s, 12.0) * 0.06);
  return c;
}

// Light arriving from the sky hemisphere on a surface of normal n (a cheap irradiance estimate).
vec3 skyAmbient(vec3 n) {
  float h = dot(n, uUp) * 0.5 + 0.5;
  return mix(vec3(0.10, 0.10, 0.09), vec3(0.28, 0.34, 0.42), h);
}

vec3 srgbToLinear(vec3 c) {
  return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
}

// Viridis, five stops (sRGB), for scalar fields.
vec3 colourMap(float t) {
  t = clamp(t, 0.0, 1.0) * 4.0;
  vec3 stops[5] = vec3[5](vec3(0.267, 0.005, 0.329), vec3(0.229, 0.322, 0.546), vec3(0.128, 0.567, 0.551),
                          vec3(0.369, 0.789, 0.383), vec3(0.993, 0.906, 0.144));
  int i = min(int(floor(t)), 3);
  return srgbToLinear(mix(stops[i], stops[i + 1], t - float(i)));
}

// Particle types: fluid, wall, dummy.
vec3 typeColour(float type) {
  if (type < 0.5) return srgbToLinear(vec3(0.20, 0.55, 0.95));
  if (type < 1.5) return srgbToLinear(vec3(0.85, 0.45, 0.20));
  return srgbToLinear(vec3(0.55, 0.55, 0.55));
}
