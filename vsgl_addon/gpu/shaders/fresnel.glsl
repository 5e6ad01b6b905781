/* Fresnel pieces shared by the raster (principled.glsl) and the shading kernel (shade.glsl):
 * twins of core/principled.f0_of_ior, core/principled_tables.fresnel_dielectric and
 * core/principled.fresnel_ratio. */

float f0_of_ior(float eta)
{
  float q = (eta - 1.0) / (eta + 1.0);
  return q * q;
}

/* exact unpolarised dielectric Fresnel (core/principled_tables.fresnel_dielectric) */
float fresnel_dielectric(float c, float eta)
{
  c = abs(c);
  float g2 = eta * eta - 1.0 + c * c;
  if (g2 <= 0.0) {
    return 1.0;
  }
  float g = sqrt(g2);
  float a = (g - c) / (g + c);
  float b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
  return min(0.5 * a * a * (1.0 + b * b), 1.0);
}

/* core/principled.fresnel_ratio: the base lobe's Fresnel at c = h.v relative to its lobe average;
 * fr from principled_layers, eta the dielectric IOR */
float fresnel_ratio(vec4 fr, float eta, float c)
{
  c = clamp(c, 0.0, 1.0);
  float s = 0.0;
  if (eta > 1.0) {
    float f0 = f0_of_ior(eta);
    s = clamp((fresnel_dielectric(c, eta) - f0) / max(1.0 - f0, 1e-12), 0.0, 1.0);
  }
  float omc = 1.0 - c;
  float p5 = omc * omc * omc * omc * omc;
  return max(fr.x + fr.y * s + fr.z * p5 + fr.w * c * p5 * omc, 0.0);
}
