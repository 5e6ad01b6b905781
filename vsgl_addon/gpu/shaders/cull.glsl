/* Per-tile VSGL culling with an error bound: the GLSL twin of core/culling (pair_bounds and
 * select). One invocation per tile bounds every VSGL twice — once into a histogram of threshold
 * buckets, once for the keep bits — rather than caching them: a work group per tile with shared
 * memory and barriers cost a CPU rasterizer several times more, and a frame has thousands of tiles to keep a
 * GPU busy. Writes the keep bits (64 VSGLs per mask texel, 16 bits per channel) and the culled
 * sum, the tile's per-pixel error bound. */
/* ANGLE_SLACK, BUCKET_SHIFT, FD and FG (the model's LOBE_FACTORS) come from core/culling as
 * defines, so the two backends share one set of constants */
#define E_F 2.718281828459045
#define BUCKETS (1 << (31 - BUCKET_SHIFT))

/* the tile's statistics (tile_stats.glsl rows) */
vec3 c, n_axis, z_axis;
float r, n_half, z_half, nv_min, a_min, a_max, count, rho_d, rho_s;

float angle_of(float cosine) { return acos(clamp(cosine, -1.0, 1.0)); }
float sq(float a) { return a * a; }

/* core/culling.glossy_coefficient_bound */
float glossy_coefficient_bound(float alpha, float nv)
{
  float a = clamp(alpha, ALPHA_MIN, 1.0);
  float z = max(nv, 0.0);
  float s = sqrt(a * a + (1.0 - a * a) * z * z);
  return 1.0 / (2.0 * M_PI_F * a * a * min(s, 2.0 * max(z, 1e-6)));
}

/* core/culling.pair_bounds for VSGL k of this tile (FLT_MAX where float32 cannot hold it) */
float pair_bound(int k)
{
  if (count <= 0.0) {
    return 0.0;
  }
  ivec2 tp = ivec2(k % tab_w, k / tab_w);
  vec4 t0 = texelFetch(vsgl_tab, tp, 0);
  vec4 t1 = texelFetch(vsgl_tab, tp + ivec2(0, tab_h), 0);
  vec4 t2 = texelFetch(vsgl_tab, tp + ivec2(0, 2 * tab_h), 0);
  vec3 axis = safe_normalize(-t1.xyz, vec3(0.0, 0.0, 1.0));
  float eta = t1.w;
  float s2 = max(t0.w, floor_lo);
  float jmax = max(max(max(t2.r, t2.g), t2.b), 0.0);
  vec3 ell = c - t0.xyz;
  float dist = length(ell);
  vec3 u = dist > 0.0 ? ell / dist : vec3(0.0);
  float d_min = max(dist - r, 0.0);
  float dm2 = d_min * d_min;
  bool inside = dm2 <= floor_hi;
  float theta_t = dist > r ? asin(clamp(r / dist, 0.0, 1.0)) : M_PI_F;
  float theta0 = inside ? 0.0 : max(angle_of(dot(u, axis)) - theta_t - ANGLE_SLACK, 0.0);
  float theta_r = max(angle_of(-dot(u, n_axis)) - theta_t - n_half - ANGLE_SLACK, 0.0);
  float cos_r = inside ? 1.0 : cos(min(theta_r, M_PI_F));
  float omc_beta = 2.0 * sq(sin(0.25 * theta0));
  float inv_s2 = s2 > 0.0 ? 1.0 / s2 : FLT_MAX;
  float t1b = min(FOUR_PI_F * min(inv_s2, FLT_MAX / FOUR_PI_F), dm2 > 0.0 ? TWO_PI_F / dm2 : FLT_MAX);
  float tail = min(inv_s2, omc_beta * dm2 > 0.0 ? 1.0 / (E_F * omc_beta * dm2) : FLT_MAX);
  float omega = min(t1b, t1b * exp(-eta * omc_beta) + sg_integral(eta) * tail);
  float b_d;
#if MODEL == 0 || MODEL == 4
  if ((int(t2.w + 0.5) & 1) == 0) {   /* the component bit of the code (gpu/shade.py) */
#if MODEL == 4
    /* the smoothed emission cosine at r <= s/d_min (core/culling.pair_bounds) */
    float spread = texelFetch(vsgl_tab, tp + ivec2(0, 3 * tab_h), 0).w;
    float clamped = spread_cosine_bound(cos(theta0), d_min > 0.0 ? spread / d_min : FLT_MAX);
    b_d = t1b * lambert_emission_clamped(cos(theta0), clamped, eta) * max(cos_r, 0.0) / M_PI_F;
#else
    b_d = t1b * lambert_cluster_emission(cos(theta0), eta) * max(cos_r, 0.0) / M_PI_F;
#endif
  }
  else {
    b_d = omega / M_PI_F;
  }
#else
  b_d = FD * omega / M_PI_F;
#endif
  float b_g = FG * glossy_coefficient_bound(a_min, nv_min) * omega;
#if MODEL != 2
  /* core/culling._directional_glossy: the receiver lobe at the angle γ between the mirror cone
   * and the product axis, and the mirror limit E·a */
  float var_hi = max(max(t0.w, floor_hi), sq(dist + r) * 4.547473508864641e-13);
  float eta_v = dm2 / var_hi;
  float delta = eta_v > eta ? asin(clamp(eta / eta_v, 0.0, 1.0)) : M_PI_F;
  float a_e = exp(-2.0 * sq(sin(0.5 * theta0)) * (eta_v > 0.0 ? eta * (eta_v / (eta + eta_v)) : 0.0));
  float one_m_a2 = max(1.0 - a_max * a_max, 0.0);
  float mirror = one_m_a2 * s2 > 0.0 ? a_e * 2.0 / (one_m_a2 * s2) : FLT_MAX;
  float gamma = clamp(angle_of(-dot(u, z_axis)) - theta_t - delta - z_half - ANGLE_SLACK, 0.0, M_PI_F);
  float lam_h = clamp(1.0 / (a_max * a_max) - 1.0, 0.0, 0.5 * SHARPNESS_MAX);
  float kappa = min(max(eta_v - eta, 0.0), SHARPNESS_MAX);
  float bound;
#  if MODEL == 0 || MODEL == 4
  float mu = lam_h / 4.0;
  float nu = 0.5 * kappa;
  float mu_c = mu + nu > 0.0 ? mu * (nu / (mu + nu)) : 0.0;
  float g = min(gamma, 0.5 * M_PI_F);
  bound = cos(g) * exp(-min(mu_c, 1e30) * sq(sin(g))) * min(b_g, mirror);
#  elif MODEL == 1
  float k_half = 2.0 * sq(sin(0.25 * gamma));
  float eta_r = min(0.5 * lam_h, SHARPNESS_MAX);
  float split = b_g * exp(-eta_r * k_half) + 2.0 * mirror * exp(-kappa * k_half);
  bound = min(min(b_g, 2.0 * mirror), split);
#  else
  float a2 = a_max * a_max;
  float beta = a2 < 1.0 ? a2 / max(1.0 - a2, FLT_MIN) : FLT_MAX;
  float wz = max(nv_min, 1e-6);
  float den = 2.0 * kappa * wz * wz;
  float lam = den > 0.0 ? min(beta + 1.0 / den, FLT_MAX) : FLT_MAX;
  float big = lam < FLT_MAX ? lam / (1.0 + lam) : 1.0;
  float q = sq(cos(0.5 * gamma)) + sq(sin(0.5 * gamma)) / max(big, FLT_MIN);
  bound = b_g / sq(max(q, 1.0));
#  endif
  b_g = a_max >= rough_cutoff ? b_g : bound;
#endif
  /* a diffuse VSGL's SG-light forms carry its clamped-cosine emission factor (core/culling) */
  if ((int(t2.w + 0.5) & 1) == 0) {
    float em = lambert_emission_ratio_bound(eta, cos(theta0));
    b_g *= em;
#if MODEL != 0 && MODEL != 4
    b_d *= em;
#endif
  }
#if MODEL == 4
  /* core/culling.box_bound: a flat Lambertian cluster's box at any smooth receiver of the tile */
  vec4 t4 = texelFetch(vsgl_tab, tp + ivec2(0, 4 * tab_h), 0);
  float w_box = t4.z;
  vec4 t6 = texelFetch(vsgl_tab, tp + ivec2(0, 6 * tab_h), 0);
  bool behind = dot(c - t0.xyz, t6.xyz) + r <= 0.0;
  bool away = angle_of(dot(z_axis, t6.xyz)) + z_half + ANGLE_SLACK <= 0.5 * M_PI_F;
  float a1 = texelFetch(vsgl_tab, tp + ivec2(0, 5 * tab_h), 0).w;
  float a2m = min(a_max * a_max, 1.0 - 1e-7);
  float cone_b = min(1.4142135623730951 * BOX_REACH * sqrt(2.0 * a2m / (1.0 - a2m)), 0.5 * M_PI_F);
  float r_box = sqrt(a1 * a1 + t6.w * t6.w);
  float cone_a = d_min > r_box ? asin(clamp(r_box / d_min, 0.0, 1.0)) : M_PI_F;
  bool outside = angle_of(-dot(u, z_axis)) - z_half - theta_t - cone_a - cone_b - ANGLE_SLACK > 0.0;
  if (w_box > 0.0 && a_min < rough_cutoff && !behind && !away && !outside) {
    /* 4π × the box's radiance 2I(η)/A (table row 4.w, planar.box_radiance) */
    b_g = max(b_g, glossy_coefficient_bound(a_min, nv_min) * min(FOUR_PI_F * t4.w, FLT_MAX) * w_box);
  }
  /* core/culling.box_diffuse_bound: the box's form factor near it, ≤ min(1, R²/d_min²) */
  float r2_box = r_box * r_box;
  if (w_box > 0.0 && !behind && dm2 < NEAR_NONE * NEAR_NONE * r2_box) {
    b_d = max(b_d, t4.w * w_box * (dm2 > r2_box ? r2_box / dm2 : 1.0));
  }
#endif
  float b = jmax * (rho_d * b_d + rho_s * b_g);
  return (b >= 0.0 && b <= FLT_MAX) ? b : FLT_MAX;
}

void main()
{
  int t = int(gl_GlobalInvocationID.x) + tile0;
  if (t >= n_tiles) {
    return;
  }
  vec4 r0 = texelFetch(stats_tab, TAB_AT(t, 0, st_w, st_h), 0);
  vec4 r1 = texelFetch(stats_tab, TAB_AT(t, 1, st_w, st_h), 0);
  vec4 r2 = texelFetch(stats_tab, TAB_AT(t, 2, st_w, st_h), 0);
  vec4 r3 = texelFetch(stats_tab, TAB_AT(t, 3, st_w, st_h), 0);
  vec4 r4 = texelFetch(stats_tab, TAB_AT(t, 4, st_w, st_h), 0);
  c = r0.xyz;
  r = r0.w;
  n_axis = r1.xyz;
  n_half = r1.w;
  z_axis = r2.xyz;
  z_half = r2.w;
  nv_min = r3.x;
  a_min = r3.y;
  a_max = r3.z;
  count = r3.w;
  rho_d = r4.x;
  rho_s = r4.y;
  /* histogram of the bounds by BUCKET_SHIFT-truncated bits (the order of non-negative floats is
   * that of their bits), then the largest bucket whose running sum stays within the budget */
  float hist[BUCKETS];
  for (int j = 0; j < BUCKETS; j++) {
    hist[j] = 0.0;
  }
  int lo = BUCKETS - 1, hi = 0;
  for (int k = 0; k < k_count; k++) {
    float b = pair_bound(k);
    int bk = int(floatBitsToUint(b) >> BUCKET_SHIFT);
    hist[bk] += b;
    lo = min(lo, bk);
    hi = max(hi, bk);
  }
  int best = -1;
  float run = 0.0, err = 0.0;
  for (int j = lo; j <= hi; j++) {
    run += hist[j];
    if (run > budget) {
      break;
    }
    best = j;
    err = run;
  }
  /* the keep bits, the bounds recomputed (cheaper than holding K of them) */
  for (int q = 0; q < q_count; q++) {
    vec4 m = vec4(0.0);
    for (int ch = 0; ch < 4; ch++) {
      uint bits = 0u;
      for (int b = 0; b < 16; b++) {
        int k = 64 * q + 16 * ch + b;
        if (k < k_count && count > 0.0 && int(floatBitsToUint(pair_bound(k)) >> BUCKET_SHIFT) > best) {
          bits |= 1u << uint(b);
        }
      }
      m[ch] = float(bits);
    }
    imageStore(mask_out, TAB_AT(t * q_count + q, 0, mask_w, 0), m);
  }
  imageStore(err_out, TAB_AT(t, 0, err_w, 0), vec4(count > 0.0 ? err : 0.0, float(best), 0.0, 0.0));
}
