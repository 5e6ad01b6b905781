/* SG / ASG / microfacet toolbox in GLSL: the float32 twins of vsgl_addon/core (numerics, sg, asg,
 * brdf, lobes). Same stable forms; every division guarded; sharpness clamped at 2^41 (H1).
 * GLSL has no erf, erfc or expm1; the replacements and their error bounds are documented below
 * and measured by tests/blender/test_gpu_backend.py against the float64 core. */
#define FLT_MIN 1.17549435e-38
#define FLT_MAX 3.40282347e+38
#define SHARPNESS_MAX 2199023255552.0
#define ALPHA_MIN 4.656612873077393e-10
#define M_PI_F 3.14159265358979
#define TWO_PI_F 6.28318530717959
#define FOUR_PI_F 12.5663706143592
#define SQRT_PI_F 1.77245385090552
#define SPREAD_MIN 1e-20      /* core/sg.SPREAD_MIN, SPREAD_U_MAX */
#define SPREAD_U_MAX 40.0

/* Item i, row r of a per-item table (textures.pack_table): rows of w × h texels, wrapped at w. */
#define TAB_AT(i, r, w, h) ivec2((i) % (w), (r) * (h) + (i) / (w))

float clamp_sharp(float e) { return clamp(e, 0.0, SHARPNESS_MAX); }

/* (e^x - 1)/x. |x| < 0.5: Maclaurin series to x^9 (truncation < 3e-11). Elsewhere the direct
 * quotient, which has no cancellation there. Higham's (u - 1)·x/log(u) is not used: GLSL's log has
 * an absolute error up to 2^-21 on [0.5, 2], which would break the trick near 0 (H4). */
float expm1_over_x(float x)
{
  if (abs(x) < 0.5) {
    float s = 1.0 / 3628800.0;
    s = s * x + 1.0 / 362880.0;
    s = s * x + 1.0 / 40320.0;
    s = s * x + 1.0 / 5040.0;
    s = s * x + 1.0 / 720.0;
    s = s * x + 1.0 / 120.0;
    s = s * x + 1.0 / 24.0;
    s = s * x + 1.0 / 6.0;
    s = s * x + 0.5;
    return s * x + 1.0;
  }
  return (exp(x) - 1.0) / x;
}

float expm1_f(float x) { return x * expm1_over_x(x); }

/* Chebyshev erfc of Numerical Recipes §6.2 (fractional error < 1.2e-7 in exact arithmetic),
 * written as t·exp(-x² + poly(t)) so the tail keeps relative precision (H13). */
float erfc_f(float x)
{
  float z = abs(x);
  float t = 1.0 / (1.0 + 0.5 * z);
  float p = 0.17087277;
  p = p * t - 0.82215223;
  p = p * t + 1.48851587;
  p = p * t - 1.13520398;
  p = p * t + 0.27886807;
  p = p * t - 0.18628806;
  p = p * t + 0.09678418;
  p = p * t + 0.37409196;
  p = p * t + 1.00002368;
  p = p * t - 1.26551223;
  float r = t * exp(-z * z + p);
  return x >= 0.0 ? r : 2.0 - r;
}

/* erf: Maclaurin series of erf(x)·√π/(2x) in x² for |x| < 0.5 (relative error < 1e-12 before
 * rounding), 1 - erfc(|x|) elsewhere (absolute error < 1.2e-7). */
float erf_f(float x)
{
  if (abs(x) < 0.5) {
    float x2 = x * x;
    float s = 1.4589169000933706e-06;
    s = s * x2 + -1.3227513227513228e-05;
    s = s * x2 + 0.00010683760683760684;
    s = s * x2 + -0.0007575757575757576;
    s = s * x2 + 0.004629629629629629;
    s = s * x2 + -0.023809523809523808;
    s = s * x2 + 0.1;
    s = s * x2 + -0.3333333333333333;
    s = s * x2 + 1.0;
    return s * x * (2.0 / SQRT_PI_F);
  }
  return sign(x) * (1.0 - erfc_f(abs(x)));
}

vec3 safe_normalize(vec3 v, vec3 fallback)
{
  float n2 = dot(v, v);
  return n2 > FLT_MIN ? v * inversesqrt(n2) : fallback;
}

/* Duff et al. 2017 orthonormal basis with n as +z (numerics.onb_duff). */
void onb_duff(vec3 n, out vec3 t, out vec3 b)
{
  float s = n.z >= 0.0 ? 1.0 : -1.0;
  float a = -1.0 / (s + n.z);
  float c = n.x * n.y * a;
  t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
  b = vec3(c, s + n.y * n.y * a, -n.y);
}

/* G(w; axis, eta) in the stable form exp(-eta/2 |w - axis|^2) (H2). */
float sg_eval(vec3 w, vec3 axis, float eta)
{
  vec3 d = w - axis;
  return exp(-0.5 * clamp_sharp(eta) * dot(d, d));
}

/* I(eta) = 4π E(-2 eta), exact as eta → 0 (H4). */
/* a pair weight that is not a finite non-negative number adds nothing (H: no NaN or Inf in a pass) */
float finite_weight(float w) { return (w >= 0.0 && w <= FLT_MAX) ? w : 0.0; }

float sg_integral(float eta) { return FOUR_PI_F * expm1_over_x(-2.0 * clamp_sharp(eta)); }

/* Product of two SGs (supplement Eq. 1) with the cancellation-free log amplitude (H3). */
void sg_product(vec3 ax1, float e1, vec3 ax2, float e2, out vec3 axis, out float kappa,
                out float log_a)
{
  e1 = clamp_sharp(e1);
  e2 = clamp_sharp(e2);
  vec3 u = e1 * ax1 + e2 * ax2;
  float k = length(u);
  vec3 d = ax1 - ax2;
  log_a = -e1 * e2 * dot(d, d) / max(k + e1 + e2, FLT_MIN);
  axis = k > FLT_MIN ? u / k : ax1;
  kappa = min(k, SHARPNESS_MAX);
}

/* Tokuyoshi 2022 sigmoid s(z, eta) of the hemispherical integrals. */
float hemi_sigmoid(float z, float eta)
{
  float t = eta * sqrt((0.5 * eta + 0.65173288269070562) /
                       (eta * eta + 1.34182800331412877 * eta + 7.22166877989567091));
  z = clamp(z, -1.0, 1.0);
  float ratio = t > 1e-4 ? erf_f(t * z) / max(erf_f(t), FLT_MIN) : z;
  return clamp(0.5 + 0.5 * ratio, 0.0, 1.0);
}

/* Fraction of a vMF above the horizon (Tokuyoshi et al. 2024 suppl. Listing 4). */
float vmf_hemispherical_integral(float z, float eta)
{
  eta = clamp_sharp(eta);
  float e = exp(-eta);
  return (e + (1.0 - e) * hemi_sigmoid(z, eta)) / (1.0 + e);
}

/* U(eta) = (1/2π)∫cos⁺G with the axis at the pole and Lw(eta) at the anti-pole (2024 §3.5a).
 * eta <= 0.5: Taylor series in m = -eta (12 terms, truncation < 1e-13), as in core/sg.py:
 * U = Σ m^k/(k+2)!,  Lw = e^-eta Σ (k+1) m^k/(k+2)!. */
const float U_TAYLOR[12] = float[12](
  0.5, 0.16666666666666666, 0.041666666666666664,
  0.008333333333333333, 0.001388888888888889, 0.0001984126984126984,
  2.48015873015873e-05, 2.7557319223985893e-06, 2.755731922398589e-07,
  2.505210838544172e-08, 2.08767569878681e-09, 1.6059043836821613e-10);
const float L_TAYLOR[12] = float[12](
  0.5, 0.3333333333333333, 0.125,
  0.03333333333333333, 0.006944444444444444, 0.0011904761904761906,
  0.00017361111111111112, 2.2045855379188714e-05, 2.48015873015873e-06,
  2.505210838544172e-07, 2.296443268665491e-08, 1.9270852604185937e-09);

float horner12(float c[12], float x)
{
  float s = c[11];
  for (int k = 10; k >= 0; k--) {
    s = s * x + c[k];
  }
  return s;
}

float clamped_cosine_pole(float eta)
{
  if (eta <= 0.5) {
    return horner12(U_TAYLOR, -eta);
  }
  return (eta - 1.0 + exp(-eta)) / (eta * eta);
}

float clamped_cosine_antipole(float eta)
{
  if (eta <= 0.5) {
    return exp(-eta) * horner12(L_TAYLOR, -eta);
  }
  float e = exp(-eta);
  return e * (expm1_over_x(-eta) - e) / eta;
}

/* C(z, eta) ≈ (1/π)∫ max(0, n·w) G(w; xi, eta) dw with z = n·xi (Tokuyoshi et al. 2024). */
float sg_clamped_cosine_integral(float z, float eta)
{
  eta = clamp_sharp(eta);
  z = clamp(z, -1.0, 1.0);
  float t = eta * sqrt(0.5 * (eta * eta + 2.7360831611272558 * eta + 17.021297781741875)
                       / (eta * (eta * eta + 4.0100826728510421 * eta) + 15.219156263147211 * eta
                          + 76.087896272360737));
  float s;
  if (t < 1e-6) {
    s = 0.5 * (1.0 + z);
  }
  else {
    s = 0.5 * (z * erfc_f(-t * z) + erfc_f(t))
        - exp(-t * t * z * z) * expm1_f(t * t * (z * z - 1.0)) / (2.0 * SQRT_PI_F * t);
    s = clamp(s, 0.0, 1.0);
  }
  float u = clamped_cosine_pole(eta);
  float lw = clamped_cosine_antipole(eta);
  return 2.0 * (lw + (u - lw) * s);
}

/* Banerjee et al. 2005: eta = r(3 - r²)/(1 - r²), 1 - r² as (1 - r)(1 + r) (H9). */
float banerjee_sharpness(float r)
{
  r = clamp(r, 0.0, 1.0);
  float den = (1.0 - r) * (1.0 + r);
  return den > 0.0 ? min(r * (3.0 - r * r) / max(den, FLT_MIN), SHARPNESS_MAX) : SHARPNESS_MAX;
}

/* Inverse of banerjee_sharpness: Peters' closed form, the large-eta asymptote above 16 (H10). */
float banerjee_mean_length(float eta)
{
  eta = clamp_sharp(eta);
  if (eta > 16.0) {
    float e0 = eta - 0.5;
    return clamp(1.0 - 1.0 / (e0 + 1.25 / e0), 0.0, 1.0);
  }
  float a = eta / 3.0;
  float c = sqrt(1.0 + 3.0 * a * a * (1.0 + a * a));
  float theta = atan(c, a * a * a) / 3.0;
  return clamp(sqrt(1.0 + a * a) * (-2.0 * sin(M_PI_F / 6.0 - theta)) + a, 0.0, 1.0);
}

/* B^-1(2.292504), the diffuse VPL lobe's mean length (core/sg.LAMBERT_MEAN_LENGTH) */
#define LAMBERT_MEAN_LENGTH 0.5749255543539332
/* the diffuse VPL lobe's sharpness: the emission correction never takes a sharper one
 * (core/sg._lambert_sharpness) */
#define LAMBERT_VMF_SHARPNESS 2.292504

/* core/sg.lambert_coherence: 1 for a coplanar diffuse cluster, -> 0 as its normals spread */
float lambert_coherence(float eta)
{
  return clamp(banerjee_mean_length(eta) / LAMBERT_MEAN_LENGTH, 0.0, 1.0);
}

/* The SG light of the VSGL with table rows t0 (μ, σ²), t1 (−ξ_e, η) at the receiver (x, n)
 * (core/shading._chunk_kernel, §4.1): the direction to its mean ω_c (n when within the σ² floor),
 * σ̃² = max(σ², d²/2^41, floor), η_V = d²/σ̃², and the product of its emission lobe with the cap,
 * a·G(ω; ξ_m, κ). */
void vsgl_incident(vec4 t0, vec4 t1, vec3 x, vec3 n, float floor_, out vec3 omega_c, out float var_t,
                   out float eta_v, out vec3 xi, out float kappa, out float log_a)
{
  vec3 ell = t0.xyz - x;
  float d2 = dot(ell, ell);
  omega_c = d2 <= floor_ ? n : ell * inversesqrt(d2);
  var_t = max(max(t0.w, d2 * 4.547473508864641e-13), floor_);  /* d²/2^41 */
  eta_v = min(d2 / var_t, SHARPNESS_MAX);
  sg_product(t1.xyz, t1.w, omega_c, eta_v, xi, kappa, log_a);
}

/* core/sg.lambert_cluster_emission: a diffuse VSGL's emission in Eq. 3, the clamped cosine of a
 * coherent cluster blended back to the vMF as its normals spread; `clamped` in place of max(0, cos) */
float lambert_emission_clamped(float cos_e, float clamped, float eta)
{
  float rho = lambert_coherence(eta);
  return rho * sg_integral(min(eta, LAMBERT_VMF_SHARPNESS)) * clamped / M_PI_F
         + (1.0 - rho) * exp(eta * (cos_e - 1.0));
}

float lambert_cluster_emission(float cos_e, float eta)
{
  return lambert_emission_clamped(cos_e, max(cos_e, 0.0), eta);
}

/* core/sg.spread_cosine: E[clamp(c + rZ, 0, 1)] = g(c) - g(c - 1), g(t) = t Phi(t/r) + r phi(t/r) */
float spread_partial(float t, float r)
{
  float u = clamp(t / r, -SPREAD_U_MAX, SPREAD_U_MAX);
  return 0.5 * t * erfc_f(-u * 0.7071067811865476) + r * exp(-0.5 * u * u) * 0.3989422804014327;
}

/* core/sg.spread_norm: N = 2[G(1) - G(-1) - G(0) + G(-2)], G(t) = (t^2 + r^2)/2 Phi(t/r) + r t phi(t/r)/2 */
float spread_antiderivative(float t, float r)
{
  float u = clamp(t / r, -SPREAD_U_MAX, SPREAD_U_MAX);
  return 0.25 * (t * t + r * r) * erfc_f(-u * 0.7071067811865476) + 0.5 * r * t * exp(-0.5 * u * u) * 0.3989422804014327;
}

float spread_norm(float r)
{
  r = max(r, SPREAD_MIN);
  return max(2.0 * (spread_antiderivative(1.0, r) - spread_antiderivative(-1.0, r) - spread_antiderivative(0.0, r)
                    + spread_antiderivative(-2.0, r)), 1.0);
}

float spread_cosine(float c, float r)
{
  return r > SPREAD_MIN ? clamp(spread_partial(c, r) - spread_partial(c - 1.0, r), 0.0, 1.0) / spread_norm(r)
                        : clamp(c, 0.0, 1.0);
}

/* core/sg.spread_cosine_bound: min(1, c+ + r/sqrt(2 pi)) */
float spread_cosine_bound(float cos_max, float r_max)
{
  return min(max(cos_max, 0.0) + r_max * 0.3989422804014327, 1.0);
}

/* core/sg.lambert_emission_ratio_bound: its maximum over directions at cosine <= cos_max */
float lambert_emission_ratio_bound(float eta, float cos_max)
{
  eta = min(eta, LAMBERT_VMF_SHARPNESS);
  float c = clamp(min(min(1.0, 1.0 / max(eta, 1e-30)), cos_max), 0.0, 1.0);
  float rho = lambert_coherence(eta);
  return rho * sg_integral(eta) * c * exp(eta * (1.0 - c)) / M_PI_F + (1.0 - rho);
}

/* ---- microfacet pieces (GGX, Fresnel = 1) --------------------------------------------------- */

/* SG sharpness of the GGX NDF in half-vector space, 2/α² - 2 (lobes.ndf_sg_sharpness). */
float ndf_sg_sharpness(float alpha)
{
  float a = max(alpha, ALPHA_MIN);
  return min(2.0 / (a * a) - 2.0, SHARPNESS_MAX);
}

/* G2/(4 z_i z_o), height-correlated Smith GGX (brdf.masking_over_4). */
float masking_over_4(float zi, float zo, float alpha)
{
  float a = max(alpha, ALPHA_MIN);
  float a2 = a * a;
  float den = zo * sqrt(a2 + (1.0 - a2) * zi * zi) + zi * sqrt(a2 + (1.0 - a2) * zo * zo);
  return 0.5 / max(den, FLT_MIN);
}

/* G2/(4 z_i z_o) where both z_i = n·v and z_o = n·l are positive, else 0. */
float masking_if_lit(vec3 n, vec3 v, vec3 l, float a)
{
  float zi = dot(n, v);
  float zo = dot(n, l);
  return (zi > 0.0 && zo > 0.0) ? masking_over_4(zi, zo, a) : 0.0;
}

/* f·cos/(D/D_peak) = D_peak G2/(4 z_i) · z_o (brdf.brdf_cos_over_ndf, §4.6 Ccoef). */
float brdf_cos_over_ndf(vec3 n, vec3 v, vec3 l, float alpha)
{
  float a = max(alpha, ALPHA_MIN);
  return min(masking_if_lit(n, v, l, a) * max(dot(n, l), 0.0) / (M_PI_F * a * a), FLT_MAX);
}

/* The GGX specular BRDF D·G2/(4 z_i z_o), F = 1 (brdf.specular_brdf); 0 below either horizon. */
float ggx_brdf(vec3 n, vec3 v, vec3 l, float alpha)
{
  float a = max(alpha, ALPHA_MIN);
  float a2 = a * a;
  float c = dot(n, safe_normalize(v + l, n));
  float den = c * c * (a2 - 1.0) + 1.0;
  return min(a2 / (M_PI_F * max(den * den, FLT_MIN)) * masking_if_lit(n, v, l, a), FLT_MAX);
}

/* Centre of the spherical-cap GGX VNDF (Dupuy & Benyoub 2023), tangent space (H14). */
vec3 dominant_visible_normal(vec3 w, float alpha)
{
  float vx = alpha * w.x;
  float vy = alpha * w.y;
  float ll = vx * vx + vy * vy;
  float t = sqrt(ll + w.z * w.z);
  float zc = w.z >= 0.0 ? t + w.z : ll / max(t - w.z, FLT_MIN);
  return safe_normalize(vec3(alpha * alpha * w.x, alpha * alpha * w.y, zc), vec3(0.0, 0.0, 1.0));
}

vec3 reflect_about(vec3 v, vec3 m) { return 2.0 * dot(v, m) * m - v; }

/* Glossy VPL lobe as an SG (lobes.vpl_glossy_lobe, §2.4): axis and sharpness. */
void vpl_glossy_lobe(vec3 n, vec3 to_light, float alpha, out vec3 axis, out float eta)
{
  n = safe_normalize(n, vec3(0.0, 0.0, 1.0));
  vec3 wl = safe_normalize(to_light, vec3(0.0, 0.0, 1.0));
  vec3 t, b;
  onb_duff(n, t, b);
  vec3 w = vec3(dot(wl, t), dot(wl, b), dot(wl, n));
  vec3 m = dominant_visible_normal(w, alpha);
  float wm = dot(w, m);
  vec3 al = reflect_about(w, m);
  axis = safe_normalize(al.x * t + al.y * b + al.z * n, vec3(0.0, 0.0, 1.0));
  eta = clamp(ndf_sg_sharpness(alpha) * m.z / max(4.0 * abs(wm), FLT_MIN), 0.0, SHARPNESS_MAX);
  /* a lobe wider than the diffuse one becomes it, its axis pulled to the normal (core/lobes) */
  float short_ = max(LAMBERT_VMF_SHARPNESS - eta, 0.0);
  if (short_ > 0.0) {
    axis = safe_normalize(eta * axis + short_ * n, vec3(0.0, 0.0, 1.0));
    eta = LAMBERT_VMF_SHARPNESS;
  }
}

/* Reflection lobe as an ASG (supplement Section A, lobes.reflection_asg). */
void reflection_asg(vec3 n, vec3 v, float alpha, out vec3 x, out vec3 y, out vec3 z,
                    out float lx, out float ly)
{
  z = reflect_about(v, n);
  vec3 t, b;
  onb_duff(n, t, b);
  vec3 xv = cross(v, n);
  x = dot(xv, xv) > 1e-14 ? normalize(xv) : t;
  x = safe_normalize(x - dot(x, z) * z, vec3(1.0, 0.0, 0.0));
  y = cross(z, x);
  float lam_h = 0.5 * ndf_sg_sharpness(alpha);
  float nv = max(dot(n, v), 1e-7);
  lx = min(lam_h / (4.0 * nv * nv), SHARPNESS_MAX);
  ly = min(lam_h / 4.0, SHARPNESS_MAX);
}

/* Lobe integral lost to the 2^41 clamps of reflection_asg (lobes.reflection_cap_ratio, H16);
 * lx, ly are the clamped bandwidths reflection_asg returned. */
float reflection_cap_ratio(float lx, float ly, vec3 n, vec3 v, float alpha)
{
  float a = max(alpha, ALPHA_MIN);
  float lam_h = max(0.5 * (2.0 / (a * a) - 2.0), 0.0);
  float nv = max(dot(n, v), 1e-7);
  float true_x = lam_h / (4.0 * nv * nv);
  float true_y = lam_h / 4.0;
  /* unclamped bandwidths (true ≤ clamped, e.g. 0 at α = 1) leave the lobe as it is */
  float rx = true_x > lx ? lx / true_x : 1.0;
  float ry = true_y > ly ? ly / true_y : 1.0;
  return sqrt(rx) * sqrt(ry);
}

/* ---- ASG products ---------------------------------------------------------------------------- */

float asg_eval(vec3 w, vec3 x, vec3 y, vec3 z, float lam, float mu)
{
  float wx = dot(w, x);
  float wy = dot(w, y);
  return max(dot(w, z), 0.0) * exp(-clamp_sharp(lam) * wx * wx - clamp_sharp(mu) * wy * wy);
}

/* ∫ ASG·SG (supplement Eq. 2), capped at 2π like core/asg.py. */
float asg_sg_product_integral(vec3 x, vec3 y, vec3 z, float lam, float mu, vec3 axis, float eta)
{
  lam = clamp_sharp(lam);
  mu = clamp_sharp(mu);
  float nu = 0.5 * clamp_sharp(eta);
  float lx = lam + nu;
  float ly = mu + nu;
  float lc = lam * nu / max(lx, FLT_MIN);
  float mc = mu * nu / max(ly, FLT_MIN);
  float val = M_PI_F * asg_eval(axis, x, y, z, lc, mc) / sqrt(max(lx * ly, FLT_MIN));
  return min(val, TWO_PI_F);
}

/* Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations (columns of V are the
 * eigenvectors). Jacobi is used rather than a closed form because it keeps small eigenvalues to
 * roughly relative precision for these positive semi-definite sums; float32 still loses the
 * smallest eigenvalue when bandwidths near 2^41 are summed (the supplement's Fig. 1 (b) finding). */
void jacobi_eigen3(inout mat3 a, out mat3 v)
{
  v = mat3(1.0);
  for (int sweep = 0; sweep < 8; sweep++) {
    /* quadratic convergence: 3–4 sweeps reach float precision */
    float off = abs(a[1][0]) + abs(a[2][0]) + abs(a[2][1]);
    if (off <= 1e-8 * (abs(a[0][0]) + abs(a[1][1]) + abs(a[2][2])) + FLT_MIN) {
      break;
    }
    for (int k = 0; k < 3; k++) {
      int p = k == 2 ? 1 : 0;
      int q = k == 0 ? 1 : 2;
      float apq = a[q][p];
      if (abs(apq) <= 1e-30 * (abs(a[p][p]) + abs(a[q][q])) + FLT_MIN) {
        continue;
      }
      float theta = (a[q][q] - a[p][p]) / (2.0 * apq);
      float t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
      if (theta == 0.0) {
        t = 1.0;
      }
      if (abs(theta) > 1e18) {
        t = 0.5 / theta;
      }
      float c = inversesqrt(t * t + 1.0);
      float s = t * c;
      mat3 r = mat3(1.0);
      r[p][p] = c;
      r[q][q] = c;
      r[q][p] = s;
      r[p][q] = -s;
      a = transpose(r) * a * r;
      v = v * r;
    }
  }
}

/* ∫ A1·A2 for two ASGs (core/asg.asg_asg_product_integral): expansion about the minimum of the
 * product's quadratic form Q1 + Q2. In float32 the matrix is formed in the frame of the sharper
 * ASG, where its form diag(λ, μ, 0) is exact: formed in world space, a bandwidth near 2^41
 * spreads its rounding error (ε·2^41 ≈ 1e5) over every entry and the small eigenvalue that sets
 * exp(−q1) is lost (the supplement's Fig. 1 (b) precision failure; the numpy path uses float64).
 * The integral is symmetric in the two lobes, so swapping them changes nothing else. */
float asg_asg_product_integral(vec3 xa, vec3 ya, vec3 za, float la, float ma,
                               vec3 xb, vec3 yb, vec3 zb, float lb, float mb)
{
  la = clamp_sharp(la);
  ma = clamp_sharp(ma);
  lb = clamp_sharp(lb);
  mb = clamp_sharp(mb);
  bool swap = max(la, ma) > max(lb, mb);
  vec3 x1 = swap ? xb : xa, y1 = swap ? yb : ya, z1 = swap ? zb : za;
  vec3 x2 = swap ? xa : xb, y2 = swap ? ya : yb, z2 = swap ? za : zb;
  float l1 = swap ? lb : la, m1 = swap ? mb : ma, l2 = swap ? la : lb, m2 = swap ? ma : mb;
  vec3 xl = vec3(dot(x1, x2), dot(x1, y2), dot(x1, z2));
  vec3 yl = vec3(dot(y1, x2), dot(y1, y2), dot(y1, z2));
  vec3 zl = vec3(dot(z1, x2), dot(z1, y2), dot(z1, z2));
  mat3 q = l1 * outerProduct(xl, xl) + m1 * outerProduct(yl, yl);
  q[0][0] += l2;
  q[1][1] += m2;
  mat3 v;
  jacobi_eigen3(q, v);
  vec3 w = vec3(q[0][0], q[1][1], q[2][2]);
  int i0 = w.x <= w.y ? (w.x <= w.z ? 0 : 2) : (w.y <= w.z ? 1 : 2);
  int i1 = i0 == 0 ? 1 : 0;
  int i2 = i0 == 2 ? 1 : 2;
  vec3 e = v[i0];
  if (dot(e, zl) + e.z < 0.0) {
    e = -e;
  }
  float gap = max((w[i1] - w[i0]) * (w[i2] - w[i0]), FLT_MIN);
  float smooth_ = max(dot(e, zl), 0.0) * max(e.z, 0.0);
  return min(smooth_ * exp(-max(w[i0], 0.0)) * M_PI_F / sqrt(gap), TWO_PI_F);
}

/* E/(π L sin²σ) of a uniform cone of half angle σ clipped to the horizon of a normal at cos θ
 * from its axis: the spherical cap's irradiance with horizon (core/lights.cap_irradiance). */
float cap_irradiance(float c, float s2)
{
  c = clamp(c, -1.0, 1.0);
  s2 = clamp(s2, 0.0, 1.0);
  float sin_s = sqrt(s2);
  if (!(abs(c) < sin_s) || !(s2 > 1e-12)) {
    return max(c, 0.0);
  }
  float sin_t = sqrt(max(1.0 - c * c, 1e-24));
  float x = sqrt(1.0 - s2) / sin_s;
  float y = clamp(-x * c / sin_t, -1.0, 1.0);
  float root = sin_t * sqrt(1.0 - y * y);
  float e = s2 * (c * acos(y) - x * root) + atan(root, x);
  return e / (M_PI_F * s2);
}

/* (falloff, cap) of a point or spot light of radius r at squared distance d2, normal at cos θ to
 * it: Cycles' sphere, or with soft falloff its facing disk (core/lights.local_light_irradiance) */
float cap_half_angle_sin2(float d2, float radius, bool soft);

vec2 local_light_irradiance(float d2, float c, float radius, bool soft)
{
  float r2 = radius * radius;
  d2 = max(d2, 1e-24);
  if (!soft && d2 <= r2) {
    return vec2(1.0 / max(r2, 1e-24), 1.0);
  }
  return vec2(1.0 / (soft ? d2 + r2 : d2), cap_irradiance(c, cap_half_angle_sin2(d2, radius, soft)));
}

/* a spot's cone mask averaged over its light's cap (half angle σ about l, weighted by n·ω): the
 * arcs of the circles about b = −axis, 32 nodes in t (core/lights.spot_cap_mask) */
float spot_cap_mask(vec3 l, vec3 n, float s2, vec3 axis, float cos_half, float width)
{
  vec3 b = -axis;
  s2 = clamp(s2, 0.0, 1.0);
  float beta = acos(clamp(dot(l, b), -1.0, 1.0));
  float sigma = asin(sqrt(s2));
  float x = clamp((dot(l, b) - cos_half) / width, 0.0, 1.0);
  float centre = x * x * (3.0 - 2.0 * x);
  if (cos(min(beta + sigma, M_PI_F)) >= cos_half + width) {
    return 1.0; /* the whole cap at the cone's full strength */
  }
  if (!(cos(max(beta - sigma, 0.0)) > cos_half)) {
    return 0.0; /* the whole cap outside the cone */
  }
  if (!(sigma > 0.0)) {
    return centre;
  }
  vec3 fb = normalize(cross(b, abs(b.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
  vec3 e = safe_normalize(l - dot(l, b) * b, fb);
  float nb = dot(n, b), ne = dot(n, e);
  float t0 = max(beta - sigma, 0.0), t1 = min(beta + sigma, M_PI_F);
  float num = 0.0, den = 0.0;
  for (int k = 0; k < 32; k++) {
    float u = (float(k) + 0.5) / 32.0;
    float t = t0 + (t1 - t0) * 0.5 * (1.0 - cos(M_PI_F * u));
    float dt = (t1 - t0) * 0.5 * M_PI_F * sin(M_PI_F * u) / 32.0;
    float st = sin(t), ct = cos(t);
    float q = st * sin(beta);
    float top = cos(sigma) - ct * cos(beta);
    float c = q > 1e-12 ? top / q : (top > 0.0 ? 2.0 : -2.0);
    float psi = acos(clamp(c, -1.0, 1.0));
    float arc = max(2.0 * psi * ct * nb + 2.0 * sin(psi) * st * ne, 0.0) * st * dt;
    float y = clamp((ct - cos_half) / width, 0.0, 1.0);
    num += y * y * (3.0 - 2.0 * y) * arc;
    den += arc;
  }
  return den > 0.0 ? num / den : centre;
}

/* sin²σ of the cap a point or spot light of radius r fills from squared distance d2
 * (core/lights.cap_half_angle_sin2) */
float cap_half_angle_sin2(float d2, float radius, bool soft)
{
  float r2 = radius * radius;
  d2 = max(d2, 1e-24);
  return soft ? r2 / (d2 + r2) : min(r2 / d2, 1.0);
}

/* a spot light of radius r's cone mask: spot_cap_mask over the cap it fills, 1 inside its sphere
 * (soft falloff off), where Cycles applies no cone (spot.h; core/lights.spot_shape_mask) */
float spot_shape_mask(vec3 l, vec3 n, float d2, float radius, bool soft, vec3 axis, float cos_half, float width)
{
  if (!soft && d2 <= radius * radius) {
    return 1.0;
  }
  return spot_cap_mask(l, n, cap_half_angle_sin2(d2, radius, soft), axis, cos_half, width);
}
