#version 450 core
#include "common.glsl"
in vec2 vUv;
uniform mat4 uInverseViewProjection;
uniform vec3 uEye;
out vec4 outColour;
void main() {
  vec4 far = uInverseViewProjection * vec4(vUv * 2.0 - 1.0, 1.0, 1.0);
  outColour = vec4(skyColour(far.xyz / far.w - uEye), 1.0);
}
