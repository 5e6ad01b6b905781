/* One-bounce indirect radiance from a VSGL table at G-buffer pixels: the GLSL twin of
 * core/shading.py (vsgl-math.md §4; receiver model chosen by the MODEL define:
 * 0 pg2015, 1 sg, 2 asg-asg, 3 sg2024, 4 planar = pg2015 with core/planar's boxes for glossy). One invocation per pixel loops over every VSGL, so no
 * pixel × VSGL temporary exists anywhere; with CULL = 1 it visits only the VSGLs its tile keeps.
 * VSGL table rows: 0 (μ, σ²), 1 (-ξ_e, η), 2 (J, code), 3 (ρ, ρI/π, η'), 4 (visibility map, σ²_vis: read
 * by vis_ratio.glsl; box weight, 2I(η)/A), 5 (e₁, a₁), 6 (n̄, a₂): the planar box (gpu/shade.vsgl_table), which
 * planar also takes for diffuse receivers near it (box_diffuse). A coated pixel adds a second GGX lobe (core/principled.py: the coat). */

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
#  if MODEL == 4
  float half_cx, half_cy, lobe_int;   /* 1/(2λx), 1/(2λy) floored, min(π/√(λxλy), 2π): box_glossy */
  float cos_cone, sin_cone;           /* the cone of √2·BOX_REACH deviations of the wider axis */
#  endif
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
#  if MODEL == 4
  L.half_cx = 0.5 / max(L.rlx, BANDWIDTH_MIN);
  L.half_cy = 0.5 / max(L.rly, BANDWIDTH_MIN);
  L.lobe_int = min(M_PI_F / sqrt(max(L.rlx * L.rly, FLT_MIN)), TWO_PI_F);
  float cone = min(1.4142135623730951 * BOX_REACH * sqrt(max(L.half_cx, L.half_cy)), 0.5 * M_PI_F);
  L.cos_cone = cos(cone);
  L.sin_cone = sin(cone);
#  endif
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
#  if MODEL == 0 || MODEL == 4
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

#if MODEL == 4
/* core/planar.box_erf: Abramowitz & Stegun 7.1.28, |error| <= 3e-7, no exponential */
float box_erf(float x)
{
  float ax = min(abs(x), ERF_CLIP);
  float p = ((((((0.0000430638 * ax + 0.0002765672) * ax + 0.0001520143) * ax + 0.0092705272) * ax
               + 0.0422820123) * ax + 0.0705230784) * ax);
  float q = 1.0 + p;
  q *= q;
  q *= q;
  q *= q;
  q *= q;
  return sign(x) * (1.0 - 1.0 / q);
}

/* core/planar.interval_mass: the mass of N(m, var) in [-a, a] */
float interval_mass(float m, float var, float a)
{
  float sd = sqrt(max(var, FLT_MIN));
  if (a - abs(m) >= BOX_REACH * sd) {
    return 1.0;     /* the interval holds BOX_REACH deviations: no erf */
  }
  float s = 1.4142135623730951 * sd;
  return clamp(0.5 * (box_erf((a - m) / s) + box_erf((a + m) / s)), 0.0, 1.0);
}

/* core/planar.rectangle_mass: v's conditional Gaussian taken at u's truncated mean */
float rectangle_mass(float u0, float v0, float cuu, float cvv, float cuv, float a1, float a2)
{
  cuu = max(cuu, FLT_MIN);
  float su = sqrt(cuu);
  float pu = interval_mass(u0, cuu, a1);
  if (pu <= 0.0) {
    return 0.0;     /* six deviations off the box across e1: the rest cannot add anything */
  }
  float ut = u0;
  if (a1 - abs(u0) < BOX_REACH * su) {
    float al = clamp((-a1 - u0) / su, -ERF_CLIP * 1.4142135623730951, ERF_CLIP * 1.4142135623730951);
    float be = clamp((a1 - u0) / su, -ERF_CLIP * 1.4142135623730951, ERF_CLIP * 1.4142135623730951);
    float phi = (exp(-0.5 * al * al) - exp(-0.5 * be * be)) * 0.3989422804014327;
    ut = clamp(u0 + su * phi / max(pu, 1e-30), -a1, a1);
  }
  float slope = cuv / cuu;
  return pu * interval_mass(v0 + slope * (ut - u0), max(cvv - cuv * slope, 0.0), a2);
}

/* core/planar.box_glossy × Ccoef (core/shading._box_lobe): lobe L's light from the soft box
 * (t5 = (e1, a1), t6 = (n̄, a2), radiance = 2I(η)/A) of the Lambertian VSGL at mu; w_dir: the
 * box point nearest the lobe's hit */
float box_glossy(Lobe L, vec3 mu, vec4 t5, vec4 t6, float radiance, out vec3 w_dir)
{
  w_dir = L.rz;
  vec3 rel = x - mu;
  vec3 nb = t6.xyz;
  vec3 e1 = t5.xyz;
  vec3 e2 = cross(nb, e1);
  float a1 = t5.w;
  float a2 = t6.w;
  float h = dot(rel, nb);
  float zn = dot(L.rz, nb);
  if (!(h > FRONT_MIN * max(a1, a2) && zn < 0.0)) {
    return 0.0;     /* behind the plane, on it (to rounding), or the lobe points away */
  }
  /* the box's bounding sphere outside the lobe's cone (core/planar.box_glossy) */
  float d = sqrt(max(dot(rel, rel), FLT_MIN));
  float sin_a = min(sqrt(a1 * a1 + a2 * a2) / d, 1.0);
  if (-dot(L.rz, rel) / d < sqrt(1.0 - sin_a * sin_a) * L.cos_cone - sin_a * L.sin_cone) {
    return 0.0;
  }
  float zs = min(zn, -PARALLEL_MIN);
  float t = h / -zs;
  float az1 = dot(L.rz, e1);
  float az2 = dot(L.rz, e2);
  float u0 = dot(rel, e1) + t * az1;
  float v0 = dot(rel, e2) + t * az2;
  float xn = dot(L.rx, nb) / zs;
  float yn = dot(L.ry, nb) / zs;
  float jx1 = dot(L.rx, e1) - xn * az1;
  float jx2 = dot(L.rx, e2) - xn * az2;
  float jy1 = dot(L.ry, e1) - yn * az1;
  float jy2 = dot(L.ry, e2) - yn * az2;
  float cx = L.half_cx * t * t;
  float cy = L.half_cy * t * t;
  float s1 = EDGE_SOFTNESS * a1;
  float s2 = EDGE_SOFTNESS * a2;
  float cuu = cx * jx1 * jx1 + cy * jy1 * jy1;
  float cvv = cx * jx2 * jx2 + cy * jy2 * jy2;
  float cuv = cx * jx1 * jx2 + cy * jy1 * jy2;
  float cuu_s = cuu + min(s1 * s1, cuu);
  float cvv_s = cvv + min(s2 * s2, cvv);
  /* the lobe's hit more than BOX_REACH deviations off the box: nothing (core/planar), decided
   * before any erf (most boxes of a wall for a sharp lobe) */
  if (abs(u0) - a1 > BOX_REACH * sqrt(cuu_s) || abs(v0) - a2 > BOX_REACH * sqrt(cvv_s)) {
    return 0.0;
  }
  float mass = rectangle_mass(u0, v0, cuu_s, cvv_s, cuv, a1, a2);
  if (mass <= 0.0) {
    return 0.0;
  }
  /* the lobe's share above the receiver's horizon line on the plane (1 beyond the clip) */
  float g1 = dot(n, e1);
  float g2 = dot(n, e2);
  float s0 = t * dot(L.rz, n);
  float q = -s0 / sqrt(2.0 * max(g1 * g1 * cuu + 2.0 * g1 * g2 * cuv + g2 * g2 * cvv, FLT_MIN));
  float above = q > -ERF_CLIP ? max(0.5 * erfc_f(min(q, ERF_CLIP)), 0.5) : 1.0;
  float w = radiance * L.lobe_int * mass / above;
  w_dir = safe_normalize(clamp(u0, -a1, a1) * e1 + clamp(v0, -a2, a2) * e2 - rel, vec3(0.0, 0.0, 1.0));
  return brdf_cos_over_ndf(n, v, w_dir, L.alpha) * L.cap_ratio * w;
}

#endif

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
#if MODEL == 4
  /* a flat Lambertian cluster's box (rows 4–6: weight, radiance 2I(η)/A, frame), read once for
   * the diffuse and the glossy receivers; glossy clusters have weight 0 */
  vec4 t4 = vec4(0.0);
  vec4 t5, t6;
  if ((code & 1) == 0) {
    t4 = texelFetch(vsgl_tab, tp + ivec2(0, 4 * tab_h), 0);
    if (t4.z > 0.0) {
      t5 = texelFetch(vsgl_tab, tp + ivec2(0, 5 * tab_h), 0);
      t6 = texelFetch(vsgl_tab, tp + ivec2(0, 6 * tab_h), 0);
    }
  }
#endif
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
#if MODEL == 0 || MODEL == 4
  if ((code & 1) == 0) {
#if MODEL == 0
    wd = sg_integral(eta_v) * lambert_cluster_emission(dot(omega_c, t1.xyz), t1.w) * max(dot(n, omega_c), 0.0)
         / M_PI_F;
#else
    /* the emission cosine smoothed by the texels' spread along the axis (row 3's w) over d
     * (core/sg.spread_cosine; d within the sigma^2 floor as omega_c takes it) */
    float c_e = dot(omega_c, t1.xyz);
    vec3 ell = t0.xyz - x;
    float r_s = min(texelFetch(vsgl_tab, tp + ivec2(0, 3 * tab_h), 0).w * inversesqrt(max(dot(ell, ell), var_floor)),
                    1e6);
    wd = sg_integral(eta_v) * lambert_emission_clamped(c_e, spread_cosine(c_e, r_s), t1.w) * max(dot(n, omega_c), 0.0)
         / M_PI_F;
#endif
  }
  else {
    wd = a * sg_integral(kappa) * max(dot(n, xi), 0.0) / M_PI_F;
  }
#else
  wd = a * sg_clamped_cosine_integral(dot(n, xi), kappa);
#endif
  wd = (code & 2) == 0 ? finite_weight(wd * inv_var) : 0.0;
#if MODEL == 4
  /* near the box, its exact irradiance faded in over distance (core/shading.near_diffuse) */
  if (t4.z > 0.0 && (code & 2) == 0) {
    float share = t4.z * near_weight(length(x - t0.xyz), t5.w, t6.w);
    if (share > 0.0) {
      wd = (1.0 - share) * wd + share * finite_weight(t4.w * box_diffuse(x, n, t0.xyz, t5, t6));
    }
  }
#endif
  float wg = 0.0;
  float wc = 0.0;
  if ((code & 4) == 0) {
    vec3 w_dom;
    float t;
    /* planar: a flat Lambertian cluster's box (weight w_box, rows 5–6) for the smooth receivers;
     * the rough shortcut, and the rest of the weight, keep the ball (core/shading._chunk_kernel) */
    float box_base = 0.0;
    float box_coat = 0.0;
#if MODEL == 4
    float radiance = t4.w;
    if (t4.z > 0.0) {
      box_base = front && base_lobe.alpha < rough_cutoff ? t4.z : 0.0;
      box_coat = front && has_coat && coat_lobe.alpha < rough_cutoff ? t4.z : 0.0;
    }
#endif
    if (box_base < 1.0) {
      wg = lobe_weight(base_lobe, xi, kappa, log_a, a, w_dom, t);
      /* the base lobe's Fresnel at the half vector of v and the product's dominant direction, as
       * far as this light picks a direction out of the lobe (core/shading._glossy) */
      wg *= 1.0 + t * (fresnel_ratio(fres, fres_eta, dot(safe_normalize(v + w_dom, n), v)) - 1.0);
      wg = (1.0 - box_base) * finite_weight(wg * inv_var);
    }
#if MODEL == 4
    if (box_base > 0.0) {
      vec3 w_box;
      float gb = box_glossy(base_lobe, t0.xyz, t5, t6, radiance, w_box);
      if (gb > 0.0) {
        t = kappa / max(kappa + base_lobe.eta_r, FLT_MIN);
        gb *= 1.0 + t * (fresnel_ratio(fres, fres_eta, dot(safe_normalize(v + w_box, n), v)) - 1.0);
        wg += box_base * finite_weight(gb);
      }
    }
#endif
    if (has_coat) {
      if (box_coat < 1.0) {
        wc = (1.0 - box_coat) * finite_weight(lobe_weight(coat_lobe, xi, kappa, log_a, a, w_dom, t) * inv_var);
      }
#if MODEL == 4
      if (box_coat > 0.0) {
        vec3 w_box;
        wc += box_coat * finite_weight(box_glossy(coat_lobe, t0.xyz, t5, t6, radiance, w_box));
      }
#endif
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
