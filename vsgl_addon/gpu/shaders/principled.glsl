/* Principled BSDF layer factors: the GLSL twin of core/principled.py (_layers, receiver_weights,
 * texel_weights). The tables of core/principled_tables.py live in one RGBA32F texture `lut`
 * (gpu/principled.py): texels (x, y), y < 32: (E, s5, t6, E_avg) at r = x/31, mu = y/31; texels
 * (x, 32 + 16 z + y), x < 16: (s, s_lobe) at r = x/15, mu = y/15, z/15. Lookups interpolate
 * linearly between nodes and clamp, as Cycles' lookup_table_read does. */

float lut_axis(float x, int size, out int i)
{
  float f = clamp(x, 0.0, 1.0) * float(size - 1);
  i = min(int(floor(f)), size - 2);
  return f - float(i);
}

vec4 lut_rmu(float r, float mu)
{
  int i, j;
  float fr = lut_axis(r, 32, i);
  float fm = lut_axis(mu, 32, j);
  vec4 a = mix(texelFetch(lut, ivec2(i, j), 0), texelFetch(lut, ivec2(i + 1, j), 0), fr);
  vec4 b = mix(texelFetch(lut, ivec2(i, j + 1), 0), texelFetch(lut, ivec2(i + 1, j + 1), 0), fr);
  return mix(a, b, fm);
}

float lut_e_avg(float r)
{
  int i;
  float fr = lut_axis(r, 32, i);
  return mix(texelFetch(lut, ivec2(i, 0), 0).w, texelFetch(lut, ivec2(i + 1, 0), 0).w, fr);
}

/* (s, s_lobe) at (r, mu, z) */
vec2 lut_s(float r, float mu, float z)
{
  int i, j, k;
  float fr = lut_axis(r, 16, i);
  float fm = lut_axis(mu, 16, j);
  float fz = lut_axis(z, 16, k);
  vec2 c[2];
  for (int dz = 0; dz < 2; dz++) {
    int y = 32 + 16 * (k + dz) + j;
    vec2 a = mix(texelFetch(lut, ivec2(i, y), 0).xy, texelFetch(lut, ivec2(i + 1, y), 0).xy, fr);
    vec2 b = mix(texelFetch(lut, ivec2(i, y + 1), 0).xy, texelFetch(lut, ivec2(i + 1, y + 1), 0).xy, fr);
    c[dz] = mix(a, b, fm);
  }
  return mix(c[0], c[1], fz);
}

float z_of_ior(float eta)
{
  return sqrt(abs((eta - 1.0) / (eta + 1.0)));
}

float fss_dielectric(float eta)
{
  return (eta - 1.0) / (4.08567 + 1.00071 * eta);
}

vec3 f82_b(vec3 f0, vec3 tint)
{
  const float f = 6.0 / 7.0;
  return (f0 + (1.0 - f0) * pow(f, 5.0)) * (7.0 / pow(f, 6.0)) * (1.0 - min(tint, vec3(1.0)));
}

/* energy compensation (principled.md §1.6): k = 1 + Fms (1 - E)/E; the albedo factor is E k */
vec3 energy_k(vec3 fss, float e, float e_avg)
{
  e = max(e, 1e-6);
  vec3 fms = fss * e_avg / max(1.0 - fss * (1.0 - e_avg), vec3(1e-12));
  return 1.0 + fms * (1.0 - e) / e;
}

struct Layers {
  vec4 fresnel;        /* the base lobe's Fresnel per light direction (core/principled.receiver_fresnel) */
  float coat;          /* w_c k_c F̄_c: the coat lobe's factor */
  float coat_albedo;
  vec3 base;           /* W [m k_m F̄_82 + (1 - m) k_d F̄_d]: the base lobe's factor */
  vec3 base_albedo;
  vec3 diffuse;        /* the diffuse albedo with its layer weights */
};

/* m0 = (base, metallic), m1 = (tint, roughness), m2 = (ior', coat weight, coat r, coat ior),
 * m3 = (coat tint, -), at view cosine mu */
Layers principled_layers(vec4 m0, vec4 m1, vec4 m2, vec4 m3, float mu)
{
  mu = clamp(mu, 0.0, 1.0);
  Layers o;
  float w_c = clamp(m2.y, 0.0, 1.0);
  float r_c = clamp(m2.z, 0.0, 1.0);
  float eta_c = max(m2.w, 1.0);
  float r = clamp(m1.w, 0.0, 1.0);
  float eta = max(m2.x, 1.0);
  float m = clamp(m0.w, 0.0, 1.0);
  /* coat */
  vec4 tc = lut_rmu(r_c, mu);
  float f0c = f0_of_ior(eta_c);
  vec2 sc = lut_s(r_c, mu, z_of_ior(eta_c));
  float k_c = energy_k(vec3(fss_dielectric(eta_c)), tc.x, lut_e_avg(r_c)).x;
  float a_c = eta_c > 1.0 ? tc.x * k_c * mix(f0c, 1.0, sc.x) : 0.0;
  /* a coat of IOR 1 reflects nothing; the tables' z = 0 node is taken at eta > 1 */
  float fbar_c = eta_c > 1.0 ? mix(f0c, 1.0, sc.y) : 0.0;
  o.coat = w_c * k_c * fbar_c;
  o.coat_albedo = w_c * tc.x * k_c * fbar_c;
  float cos_t = sqrt(max(1.0 - (1.0 - mu * mu) / (eta_c * eta_c), 0.0));
  vec3 tint_t = pow(max(m3.rgb, vec3(0.0)), vec3(1.0 / max(cos_t, 1e-6)));
  vec3 below = w_c > 0.0 ? clamp(1.0 - w_c * a_c, 0.0, 1.0) * (1.0 + w_c * (tint_t - 1.0)) : vec3(1.0);
  /* metal (F82 tint) and dielectric share the base roughness */
  vec4 tb = lut_rmu(r, mu);
  float e_avg = lut_e_avg(r);
  vec3 f0m = clamp(m0.rgb, 0.0, 1.0);
  vec3 b = f82_b(f0m, m1.rgb);
  vec3 k_m = energy_k(f0m + (1.0 - f0m) / 21.0 - b / 126.0, tb.x, e_avg);
  vec3 fbar_m = clamp(f0m + (1.0 - f0m) * tb.y - b * tb.z, 0.0, 1.0);
  vec3 f0t = f0_of_ior(eta) * m1.rgb;
  float f0 = f0_of_ior(eta);
  float s_avg = clamp((fss_dielectric(eta) - f0) / max(1.0 - f0, 1e-12), 0.0, 1.0);
  vec3 k_d = energy_k(mix(f0t, vec3(1.0), s_avg), tb.x, e_avg);
  vec2 sd = lut_s(r, mu, z_of_ior(eta));
  bool has_d = eta > 1.0;
  vec3 fbar_d = mix(f0t, vec3(1.0), sd.y);
  vec3 a_d = has_d ? tb.x * k_d * mix(f0t, vec3(1.0), sd.x) : vec3(0.0);
  o.base = below * (m * k_m * fbar_m + (has_d ? (1.0 - m) * k_d * fbar_d : vec3(0.0)));
  /* channel means of A + B s_d(c) + C (1-c)^5 + D c(1-c)^6 over the lobe average */
  vec3 ca = below * (m * k_m * f0m + (has_d ? (1.0 - m) * k_d * f0t : vec3(0.0)));
  vec3 cb = has_d ? below * (1.0 - m) * k_d * (1.0 - f0t) : vec3(0.0);
  vec3 cc = below * m * k_m * (1.0 - f0m);
  vec3 cd = -below * m * k_m * b;
  float base_mean = (o.base.r + o.base.g + o.base.b) / 3.0;
  o.fresnel = base_mean > 0.0 ? vec4(ca.r + ca.g + ca.b, cb.r + cb.g + cb.b, cc.r + cc.g + cc.b,
                                     cd.r + cd.g + cd.b) / (3.0 * base_mean)
                              : vec4(1.0, 0.0, 0.0, 0.0);
  o.base_albedo = below * tb.x * (m * k_m * fbar_m + (has_d ? (1.0 - m) * k_d * fbar_d : vec3(0.0)));
  o.diffuse = below * (1.0 - m) * clamp(1.0 - max(a_d.r, max(a_d.g, a_d.b)), 0.0, 1.0) * m0.rgb;
  return o;
}

/* 6-node Gauss-Legendre on [0, 1] (core/principled.TEXEL_NODES) for a texel's diffuse weight */
const float GL6_X[6] = float[6](0.033765242898424, 0.169395306766868, 0.380690406958402,
                                0.619309593041598, 0.830604693233132, 0.966234757101576);
const float GL6_W[6] = float[6](0.171324492379170, 0.360761573048139, 0.467913934572691,
                                0.467913934572691, 0.360761573048139, 0.171324492379170);

/* core/principled.texel_weights: (diffuse albedo averaged over emission cosines, glossy albedo
 * at the light's cosine incl. the coat, GGX alpha of the one glossy lobe) */
void principled_texel(vec4 m0, vec4 m1, vec4 m2, vec4 m3, float mu_light, out vec3 albedo,
                      out vec3 spec, out float alpha)
{
  albedo = vec3(0.0);
  for (int i = 0; i < 6; i++) {
    albedo += GL6_W[i] * GL6_X[i] * principled_layers(m0, m1, m2, m3, GL6_X[i]).diffuse;
  }
  Layers o = principled_layers(m0, m1, m2, m3, mu_light);
  spec = o.base_albedo + o.coat_albedo;
  float r = o.coat_albedo > (o.base_albedo.r + o.base_albedo.g + o.base_albedo.b) / 3.0 ? m2.z : m1.w;
  alpha = clamp(r * r, 4.656612873077393e-10, 1.0);
}
