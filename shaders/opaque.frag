#version 450 core
#include "common.glsl"
#include "shadow.glsl"
// Lit opaque surfaces: sky ambient plus the sun; the ground as a checker.
in vec3 vWorld;
in vec3 vNormal;
in vec4 vLight;
in vec3 vEyePosition;
uniform vec3 uColour;
uniform int uChecker;
uniform float uCheckerSize;
uniform vec3 uAxisA;
uniform vec3 uAxisB;
out vec4 outColour;
void main() {
  vec3 n = normalize(vNormal);
  if (!gl_FrontFacing) n = -n;
  vec3 albedo = uColour;
  if (uChecker != 0) {
    // Box-filtered checker (the pixel's footprint averaged), so that far squares fade to grey, not moire.
    vec2 p = vec2(dot(vWorld, uAxisA), dot(vWorld, uAxisB)) / uCheckerSize;
    vec2 w = fwidth(p) + 1e-4;
    vec2 i = 2.0 * (abs(fract((p - 0.5 * w) * 0.5) - 0.5) - abs(fract((p + 0.5 * w) * 0.5) - 0.5)) / w;
    albedo = mix(vec3(0.12, 0.12, 0.13), vec3(0.62, 0.60, 0.55), 0.5 + 0.5 * i.x * i.y);
  }
  float sun = max(dot(n, uSunDirection), 0.0) * sunVisibility(vLight, n);
  outColour = vec4(albedo * (skyAmbient(n) + kSunColour * 0.32 * sun), 1.0);
}
