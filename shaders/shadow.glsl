// Sun shadow lookup with 3x3 percentage-closer filtering (pasted in by #include "shadow.glsl").
uniform sampler2DShadow uShadowMap;
uniform int uShadows;
float sunVisibility(vec4 light, vec3 n) {
  if (uShadows == 0) return 1.0;
  vec3 p = light.xyz / light.w * 0.5 + 0.5;
  if (any(lessThan(p, vec3(0.0))) || any(greaterThan(p, vec3(1.0)))) return 1.0;
  float bias = 0.0015 + 0.003 * (1.0 - max(dot(n, uSunDirection), 0.0));
  vec2 texel = 1.0 / vec2(textureSize(uShadowMap, 0));
  float sum = 0.0;
  for (int y = -1; y <= 1; ++y)
    for (int x = -1; x <= 1; ++x) sum += texture(uShadowMap, vec3(p.xy + vec2(x, y) * texel, p.z - bias));
  return sum / 9.0;
}
