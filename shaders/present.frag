#version 450 core
// The resolved linear image, exposed and encoded to sRGB (IEC 61966-2-1) for an 8-bit target.
in vec2 vUv;
uniform sampler2D uImage;
uniform float uExposure;
out vec4 outColour;
void main() {
  vec3 c = clamp(texture(uImage, vUv).rgb * uExposure, 0.0, 1.0);
  vec3 encoded = mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
  outColour = vec4(encoded, 1.0);
}
