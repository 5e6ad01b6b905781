/* One-bounce indirect radiance from a VSGL table at G-buffer pixels: the GLSL twin of
 * core/shading.py (vsgl-math.md §4; receiver model chosen by the MODEL define:
 * 0 pg2015, 1 sg, 2 asg-asg, 3 sg2024). One invocation per pixel loops over every VSGL, so no
 * pixel × VSGL temporary exists anywhere; with CULL = 1 it visits only the VSGLs its tile keeps.
 * VSGL table rows: 0 (μ, σ²), 1 (-ξ_e, η), 2 (J, code), 3 (ρ, ρI/π, η'), 4 (visibility map, σ²_vis: read
 * by vis_ratio.glsl). A coated pixel adds a second GGX lobe (core/principled.py: the coat). */

float ggx_g1(float z, float alpha)
{
  float a2 = alpha * alpha;
  float zc = clamp(z, 1e-7, 1.0);
  return 2.0 * zc / (zc + sqrt(a2 + (1.0 - a2) * zc * zc));
}

/* Per-pixel part of Eq. 12 of Tokuyoshi et al. 2024 (core/shading._sg2024_glossy). */
struct Pixel2024 {
  vec3 t, b, w, r_d;
  float wz, mxx, myy, mxy, det4m, beta, kappa_r, g1v;
};

Pixel2024 setup_2024(vec3 n, vec3 v, float alpha)
{
  Pixel2024 P;
  onb_duff(n, P.t, P.b);
  P.w = vec3(dot(v, P.t), dot(v, P.b), dot(v, n));
  P.wz = max(P.w.z, 1e-6);
  float wxy = sqrt(P.w.x * P.w.x + P.w.y * P.w.y);
  float vx = wxy > 0.0 ? P.w.x / wxy : 1.0;
  float vy = wxy > 0.0 ? P.w.y / wxy : 0.0;
  float ja = 0.5;
  float jb = 0.5 / P.wz;
  P.mxx = (vx * ja) * (vx * ja) + (vy * jb) * (vy * jb);
  P.myy = (vy * ja) * (vy * ja) + (vx * jb) * (vx * jb);
  P.mxy = vx * vy * (ja * ja - jb * jb);
  P.det4m = 1.0 / (4.0 * P.wz * P.wz);
  float a2 = alpha * alpha;
  /* β ≥ 1e15 and s² ≥ 1e15 (below) give A_f = I to float precision: clamping them keeps every
   * later product finite without changing the result. */
  P.beta = min(a2 / max(1.0 - a2, FLT_MIN), 1e15);
  P.kappa_r = (1.0 - a2) / max(2.0 * a2, FLT_MIN);
  vec3 wl = vec3(P.w.x, P.w.y, P.wz);
  vec3 md = dominant_visible_normal(wl, alpha);
  vec3 rl = reflect_about(wl, md);
  P.r_d = rl.x * P.t + rl.y * P.b + rl.z * n;
  P.g1v = ggx_g1(P.wz, alpha);
  return P;
}

float glossy_2024(Pixel2024 P, vec3 n, float alpha, vec3 xi, float kappa, float log_a)
{
  float s2 = min(1.0 / max(kappa, FLT_MIN), 1e15);
  float be = P.beta;
  float axx = be + 2.0 * s2 * P.mxx;
  float ayy = be + 2.0 * s2 * P.myy;
  float axy = 2.0 * s2 * P.mxy;
  /* the expanded determinant with the §4.5 cross term; the per-diagonal map where it would
   * overflow (H12), decided in log2 so no Inf is ever formed */
  bool fin = log2(s2) + log2(max(be * (P.mxx + P.myy), FLT_MIN)) < 118.0 &&
             2.0 * log2(s2) + log2(P.det4m) < 118.0;
  float fxx, fyy, fxy;
  if (fin) {
    float det = be * be + 2.0 * s2 * (be * P.myy + be * P.mxx) + s2 * s2 * P.det4m;
    float den = 1.0 + axx + ayy + det;
    fxx = (axx + det) / den;
    fyy = (ayy + det) / den;
    fxy = axy / den;
  }
  else {
    fxx = axx / (axx + 1.0);
    fyy = ayy / (ayy + 1.0);
    fxy = 0.0;
  }
  float fdet = max(fxx * fyy - fxy * fxy, FLT_MIN);
  vec3 xl = vec3(dot(xi, P.t), dot(xi, P.b), dot(xi, n));
  vec3 h = safe_normalize(P.w + xl, vec3(0.0, 0.0, 1.0));
  float q = min((fyy * h.x * h.x - 2.0 * fxy * h.x * h.y + fxx * h.y * h.y) / fdet + h.z * h.z,
                1e18);
  float d = 1.0 / max(M_PI_F * sqrt(fdet) * q * q, FLT_MIN);
  float proj = sqrt(max(fxx * P.w.x * P.w.x + 2.0 * fxy * P.w.x * P.w.y + fyy * P.w.y * P.w.y
                        + P.wz * P.wz, FLT_MIN));
  float p = d / (4.0 * proj);
  vec3 u_p = P.kappa_r * P.r_d + kappa * xi;
  float kp = length(u_p);
  float vis = vmf_hemispherical_integral(dot(safe_normalize(u_p, n), n), kp);
  float zl = dot(xi, n);
  float g_ratio = 1.0;
  if (zl > 0.0) {
    float zc = clamp(zl, 1e-7, 1.0);
    g_ratio = masking_over_4(P.wz, zc, alpha) * 4.0 * P.wz * zc / P.g1v;
  }
  return exp(log_a) * vis * p * sg_integral(kappa) * g_ratio;
}


/* One GGX lobe of the receiver (the base, or the coat), set up once per pixel. */
struct Lobe {
  float alpha;
#if MODEL == 3
  Pixel2024 P;
#else
  vec3 rx, ry, rz;
  float rlx, rly, eta_r, cap_ratio;
#endif
};

Lobe setup_lobe(vec3 n, vec3 v, float alpha)
{
  Lobe L;
  L.alpha = alpha;
#if MODEL == 3
  L.P = setup_2024(n, v, alpha);
#else
  reflection_asg(n, v, alpha, L.rx, L.ry, L.rz, L.rlx, L.rly);
  L.eta_r = 2.0 * sqrt(L.rlx * L.rly);
  L.cap_ratio = reflection_cap_ratio(L.rlx, L.rly, n, v, alpha);
#endif
  return L;
}

/* The receiver, set once per pixel in main() and read by shade_pair(). */
vec3 x, n, v;
bool front, has_coat;
vec3 acc_d, acc_g, acc_c;
Lobe base_lobe, coat_lobe;
vec4 fres;        /* the base lobe's Fresnel coefficients (g_fres) and IOR (g_pos.w) */
float fres_eta;

/* The glossy weight of lobe L for the SG light (xi, kappa, amplitude a = exp(log_a)). */
float lobe_weight(Lobe L, vec3 xi, float kappa, float log_a, float a, out vec3 w_dom, out float t)
{
  w_dom = xi;
  t = 1.0;
  if (!front) {
    return 0.0;
  }
  if (L.alpha >= rough_cutoff) {
    /* rough-receiver shortcut (core.shading._rough_glossy): the BRDF at the light lobe axis */
    return ggx_brdf(n, v, xi, L.alpha) * max(dot(n, xi), 0.0) * a * sg_integral(kappa);
  }
#if MODEL == 3
  w_dom = safe_normalize(L.P.kappa_r * L.P.r_d + kappa * xi, n);
  t = kappa / max(kappa + L.P.kappa_r, FLT_MIN);
  return glossy_2024(L.P, n, L.alpha, xi, kappa, log_a);
#else
  w_dom = safe_normalize(L.eta_r * L.rz + kappa * xi, vec3(0.0, 0.0, 1.0));
  t = kappa / max(kappa + L.eta_r, FLT_MIN);
  float coef = brdf_cos_over_ndf(n, v, w_dom, L.alpha) * L.cap_ratio;
#  if MODEL == 0
  float integral = asg_sg_product_integral(L.rx, L.ry, L.rz, L.rlx, L.rly, xi, kappa);
#  elif MODEL == 1
  vec3 xi2;
  float k2, la2;
  sg_product(L.rz, L.eta_r, xi, kappa, xi2, k2, la2);
  float integral = exp(la2) * sg_integral(k2);
#  else
  vec3 tl, bl;
  onb_duff(xi, tl, bl);
  float integral = asg_asg_product_integral(L.rx, L.ry, L.rz, L.rlx, L.rly, tl, bl, xi,
                                            0.5 * kappa, 0.5 * kappa);
#  endif
  return coef * a * integral;
#endif
}

/* Adds the diffuse and glossy weights × J of the VSGL at table position tp. */
void shade_pair(ivec2 tp)
{
  vec4 t0 = texelFetch(vsgl_tab, tp, 0);
  vec4 t1 = texelFetch(vsgl_tab, tp + ivec2(0, tab_h), 0);
  vec4 t2 = texelFetch(vsgl_tab, tp + ivec2(0, 2 * tab_h), 0);
  vec3 omega_c, xi;
  float var_t, eta_v, kappa, log_a;
  vsgl_incident(t0, t1, x, n, var_floor, omega_c, var_t, eta_v, xi, kappa, log_a);
  float inv_var = 1.0 / var_t;
  /* t2.w = component + 2 (hidden from diffuse receivers) + 4 (from glossy ones), gpu/shade.py */
  int code = int(t2.w + 0.5);
  float a = exp(log_a);
  if ((code & 1) == 0) {
    /* a diffuse VSGL's clamped-cosine emission at the cap's axis (core/sg.lambert_emission_ratio;
     * row 3 holds its constants, gpu/shade.vsgl_table; bounded, so no logarithm per pair) */
    vec4 t3 = texelFetch(vsgl_tab, tp + ivec2(0, 3 * tab_h), 0);
    float c = dot(omega_c, t1.xyz);
    float ratio = t3.y * max(c, 0.0) * exp(t3.z * (1.0 - c)) + (1.0 - t3.x);
    a *= ratio;
#if MODEL == 3
    log_a = ratio > 0.0 ? log_a + log(ratio) : -FLT_MAX;
#endif
  }
  float wd;
#if MODEL == 0
  if ((code & 1) == 0) {
    wd = sg_integral(eta_v) * lambert_cluster_emission(dot(omega_c, t1.xyz), t1.w) * max(dot(n, omega_c), 0.0)
         / M_PI_F;
  }
  else {
    wd = a * sg_integral(kappa) * max(dot(n, xi), 0.0) / M_PI_F;
  }
#else
  wd = a * sg_clamped_cosine_integral(dot(n, xi), kappa);
#endif
  wd = (code & 2) == 0 ? finite_weight(wd * inv_var) : 0.0;
  float wg = 0.0;
  float wc = 0.0;
  if ((code & 4) == 0) {
    vec3 w_dom;
    float t;
    wg = lobe_weight(base_lobe, xi, kappa, log_a, a, w_dom, t);
    /* the base lobe's Fresnel at the half vector of v and the product's dominant direction, as
     * far as this light picks a direction out of the lobe (core/shading._glossy) */
    wg *= 1.0 + t * (fresnel_ratio(fres, fres_eta, dot(safe_normalize(v + w_dom, n), v)) - 1.0);
    wg = finite_weight(wg * inv_var);
    if (has_coat) {
      wc = finite_weight(lobe_weight(coat_lobe, xi, kappa, log_a, a, w_dom, t) * inv_var);
    }
  }
  acc_d += wd * t2.rgb;
  acc_g += wg * t2.rgb;
  acc_c += wc * t2.rgb;
}

void main()
{
  ivec2 px = ivec2(gl_GlobalInvocationID.xy) + ivec2(0, row0);
  if (px.x >= size.x || px.y >= size.y) {
    return;
  }
  acc_d = vec3(0.0);
  acc_g = vec3(0.0);
  acc_c = vec3(0.0);
  /* albedo.w: the coat lobe's factor, normal.w its GGX alpha (gpu/raster.py) */
  vec4 albedo = texelFetch(g_albedo, px, 0);
  vec4 spec = texelFetch(g_spec, px, 0);
  if (load_receiver(px, x, n, v)) {
    front = dot(n, v) > 0.0;
    base_lobe = setup_lobe(n, v, clamp(spec.w, ALPHA_MIN, 1.0));
    has_coat = albedo.w > 0.0;
    fres = texelFetch(g_fres, px, 0);
    fres_eta = max(texelFetch(g_pos, px, 0).w, 1.0);
    if (has_coat) {
      coat_lobe = setup_lobe(n, v, clamp(texelFetch(g_nor, px, 0).w, ALPHA_MIN, 1.0));
    }
#if CULL
    /* the VSGLs this pixel's tile keeps (core/culling.py, gpu/cull.py): 64 per mask texel,
     * 16 bits per channel (exact in float32), the set bits visited with findLSB — a loop that
     * runs once per kept VSGL (a bit test per VSGL costs a CPU rasterizer a masked pair each) */
    /* from the work group's id, not the pixel's: a work group lies in one tile (LOCAL divides
     * TILE), and a value the compiler can see is uniform keeps the loops below uniform */
    ivec2 wg = ivec2(gl_WorkGroupID.xy) * LOCAL_SIZE + ivec2(0, row0);
    int tile = (wg.y / TILE) * tiles_x + wg.x / TILE;
    for (int q = 0; q < q_count; q++) {
      vec4 m = texelFetch(cull_mask, TAB_AT(tile * q_count + q, 0, mask_w, 0), 0);
      for (int c = 0; c < 4; c++) {
        uint bits = uint(m[c]);
        while (bits != 0u) {
          int kk = 64 * q + 16 * c + findLSB(bits);
          bits &= bits - 1u;
          ivec2 tp = ivec2(kk, 0);
          if (tab_h > 1) {         /* more than one table row (4096+ VSGLs): divide */
            tp = ivec2(kk % tab_w, kk / tab_w);
          }
          shade_pair(tp);
        }
      }
    }
#else
    /* the table position of VSGL k (TAB_AT) advanced incrementally: no integer division per pair */
    ivec2 tp = ivec2(0, 0);
    for (int k = 0; k < k_count; k++) {
      shade_pair(tp);
      tp.x += 1;
      if (tp.x == tab_w) {
        tp = ivec2(0, tp.y + 1);
      }
    }
#endif
  }
  imageStore(out_diffuse, px, vec4(albedo.rgb * acc_d, 1.0));
  imageStore(out_glossy, px, vec4(spec.rgb * acc_g + albedo.w * acc_c, 1.0));
}
