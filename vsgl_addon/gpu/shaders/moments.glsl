/* Power-weighted VSGL moments of one cluster per work group (core/vsgl._cluster_moments and
 * generate, §2.6–§2.7). A cluster is a texel rectangle (y0, y1, x0, x1) of one component; every
 * clustering the core has (two, tiles, texels, importance k-d cells) is a list of rectangles.
 * Each of the GROUP threads sums a strided subset, then a shared-memory tree adds the partial sums
 * (pairwise summation: error O(ε log n) instead of O(ε n)). The variance is a second pass about μ,
 * exact where E|y|² − |μ|² would cancel (H7). Positions are relative to the frame's local origin
 * (H8). Output rows: 0 (μ, σ²), 1 (−ξ_e, η), 2 (J, component), 3 (Φ, W), 4 (δ, n̄) with n̄ the
 * power-weighted mean surface normal and δ = max (y − μ)·n̄ ≥ 0, where the visibility maps lift
 * their centre (core/vsgl.VSGLSet.lift, .normal), 5 (Σxx, Σyy, Σzz, 0) and 6 (Σxy, Σxz, Σyz, 0):
 * the power-weighted covariance about μ (VSGLSet.covariance; σ² = tr Σ/2), 7 (Σω(y − μ)(c − c̄)/W, 0)
 * with c the texel's column (VSGLSet.grid: the direction the cluster's rows run along), and in w the
 * texels that carry power (VSGLSet.texels). A cluster cut along its normal counts only the texels
 * of its rectangle that carry its label. */
#define GROUP 256
#define IN_CLUSTER(px) (label < 0.0 || abs(texelFetch(labels, px, 0)[comp] - label) < 0.5)
#define LAMBERT_MEAN_LENGTH 0.5749255543539332
shared float s_w[GROUP];
shared vec3 s_y[GROUP];
shared vec3 s_r[GROUP];
shared vec3 s_p[GROUP];
shared vec3 s_n[GROUP];
shared float s_c[GROUP];
shared float s_k[GROUP];

void reduce_shared(uint lid)
{
  for (uint stride = uint(GROUP) / 2u; stride > 0u; stride >>= 1u) {
    if (lid < stride) {
      s_w[lid] += s_w[lid + stride];
      s_y[lid] += s_y[lid + stride];
      s_r[lid] += s_r[lid + stride];
      s_p[lid] += s_p[lid + stride];
      s_n[lid] += s_n[lid + stride];
      s_c[lid] += s_c[lid + stride];
      s_k[lid] += s_k[lid + stride];
    }
    barrier();
  }
}

void main()
{
  int cid = int(gl_WorkGroupID.x) + cluster0;
  uint lid = gl_LocalInvocationID.x;
  vec4 rect = texelFetch(clusters, TAB_AT(cid, 0, tab_w, tab_h), 0);
  vec4 row1 = texelFetch(clusters, TAB_AT(cid, 1, tab_w, tab_h), 0);
  int comp = int(row1.x + 0.5);
  /* a cluster cut along its normal shares its rectangle with its sibling: it counts the texels
   * labelled with its id (core/vsgl.importance_partition); label < 0: the whole rectangle */
  float label = row1.y;
  int y0 = int(rect.x + 0.5), y1 = int(rect.y + 0.5), x0 = int(rect.z + 0.5), x1 = int(rect.w + 0.5);
  int wdt = max(x1 - x0, 1);
  int count = max(y1 - y0, 0) * max(x1 - x0, 0);

  float w_acc = 0.0;
  float c_acc = 0.0;
  float k_acc = 0.0;
  vec3 y_acc = vec3(0.0), r_acc = vec3(0.0), p_acc = vec3(0.0), n_acc = vec3(0.0);
  for (int i = int(lid); i < count; i += GROUP) {
    ivec2 px = ivec2(x0 + i % wdt, y0 + i / wdt);
    vec4 pw = comp == 0 ? texelFetch(vpl_d, px, 0) : texelFetch(vpl_s, px, 0);
    if (pw.w > 0.0 && IN_CLUSTER(px)) {
      vec3 pos = texelFetch(r_pos, px, 0).xyz;
      vec3 nrm = safe_normalize(texelFetch(r_nor, px, 0).xyz, vec3(0.0, 0.0, 1.0));
      n_acc += pw.w * nrm;
      vec3 axis;
      float ml;
      if (comp == 0) {
        axis = nrm;
        ml = LAMBERT_MEAN_LENGTH;
      }
      else {
        vec4 lobe = texelFetch(vpl_lobe, px, 0);
        axis = lobe.xyz;
        ml = lobe.w;
      }
      w_acc += pw.w;
      c_acc += pw.w * float(px.x);
      k_acc += 1.0;
      y_acc += pw.w * pos;
      r_acc += (pw.w * ml) * axis;
      p_acc += pw.rgb;
    }
  }
  s_w[lid] = w_acc;
  s_y[lid] = y_acc;
  s_r[lid] = r_acc;
  s_p[lid] = p_acc;
  s_n[lid] = n_acc;
  s_c[lid] = c_acc;
  s_k[lid] = k_acc;
  barrier();
  reduce_shared(lid);
  float W = s_w[0];
  vec3 mu = W > 0.0 ? s_y[0] / W : vec3(0.0);
  vec3 res = W > 0.0 ? s_r[0] / W : vec3(0.0);
  vec3 power = s_p[0];
  float col = W > 0.0 ? s_c[0] / W : 0.0;
  float powered = s_k[0];
  barrier();

  /* second pass: Σ w (y − μ)(y − μ)ᵀ and max (y − μ)·n̄ */
  float r_len = length(res);
  vec3 xi = r_len > 0.0 ? res / r_len : vec3(0.0, 0.0, 1.0);
  vec3 nbar = safe_normalize(s_n[0], xi);
  vec3 diag_acc = vec3(0.0), off_acc = vec3(0.0), grid_acc = vec3(0.0);
  float lift = 0.0;
  for (int i = int(lid); i < count; i += GROUP) {
    ivec2 px = ivec2(x0 + i % wdt, y0 + i / wdt);
    float w = comp == 0 ? texelFetch(vpl_d, px, 0).w : texelFetch(vpl_s, px, 0).w;
    if (w > 0.0 && IN_CLUSTER(px)) {
      vec3 d = texelFetch(r_pos, px, 0).xyz - mu;
      diag_acc += w * d * d;
      off_acc += w * vec3(d.x * d.y, d.x * d.z, d.y * d.z);
      grid_acc += (w * (float(px.x) - col)) * d;
      lift = max(lift, dot(d, nbar));
    }
  }
  s_y[lid] = diag_acc;
  s_p[lid] = off_acc;
  s_r[lid] = grid_acc;
  s_w[lid] = lift;
  barrier();
  for (uint stride = uint(GROUP) / 2u; stride > 0u; stride >>= 1u) {
    if (lid < stride) {
      s_y[lid] += s_y[lid + stride];
      s_p[lid] += s_p[lid + stride];
      s_r[lid] += s_r[lid + stride];
      s_w[lid] = max(s_w[lid], s_w[lid + stride]);
    }
    barrier();
  }
  if (lid == 0u) {
    vec3 diag = W > 0.0 ? s_y[0] / W : vec3(0.0);
    vec3 off = W > 0.0 ? s_p[0] / W : vec3(0.0);
    float var = 0.5 * (diag.x + diag.y + diag.z);
    float eta = min(banerjee_sharpness(clamp(r_len, 0.0, 1.0)), SHARPNESS_MAX);
    vec3 j = power / (TWO_PI_F * sg_integral(eta));
    imageStore(vsgl_out, TAB_AT(cid, 0, tab_w, tab_h), vec4(mu, var));
    imageStore(vsgl_out, TAB_AT(cid, 1, tab_w, tab_h), vec4(-xi, eta));
    imageStore(vsgl_out, TAB_AT(cid, 2, tab_w, tab_h), vec4(W > 0.0 ? j : vec3(0.0), float(comp)));
    imageStore(vsgl_out, TAB_AT(cid, 3, tab_w, tab_h), vec4(power, W));
    imageStore(vsgl_out, TAB_AT(cid, 4, tab_w, tab_h), vec4(s_w[0], nbar));
    imageStore(vsgl_out, TAB_AT(cid, 5, tab_w, tab_h), vec4(diag, 0.0));
    imageStore(vsgl_out, TAB_AT(cid, 6, tab_w, tab_h), vec4(off, 0.0));
    imageStore(vsgl_out, TAB_AT(cid, 7, tab_w, tab_h), vec4(W > 0.0 ? s_r[0] / W : vec3(0.0), powered));
  }
}
