/* Direct light at the camera G-buffer: the GLSL twin of core/direct.py (direct, shadow, ambient).
 * Samples table (gpu/direct.sample_table), per sample: 0 (position, kind), 1 (axis, element area),
 * 2 (power, diffuse factor), 3 (cone, glossy factor, 0), 4 (first shadow face, face count, radius,
 * soft falloff).
 * Face table (gpu/direct.face_table), per face: 0–3 view_proj rows, 4 (eye, ortho), 5 (axis,
 * texel side), 6 (atlas x, atlas y, resolution, front half). */

vec4 sample_row(int i, int r) { return texelFetch(samples_tab, TAB_AT(i, r, s_w, s_h), 0); }
vec4 face_row(int i, int r) { return texelFetch(faces_tab, TAB_AT(i, r, f_w, f_h), 0); }

/* core/direct.shadow: the first face that holds the (normal-offset) point decides, 3×3 PCF */
float shadow_lookup(int first, int count, vec3 x, vec3 nn)
{
  for (int f = first; f < first + count; f++) {
    vec4 e = face_row(f, 4);
    vec4 a = face_row(f, 5);
    vec4 at = face_row(f, 6);
    bool ortho = e.w > 0.5;
    float tw = ortho ? a.w : a.w * length(x - e.xyz);
    vec4 o = vec4(x + nn * (SHADOW_OFFSET * tw), 1.0);
    vec4 clip = vec4(dot(face_row(f, 0), o), dot(face_row(f, 1), o), dot(face_row(f, 2), o), dot(face_row(f, 3), o));
    if (!(clip.w > 1e-30)) {
      continue;
    }
    vec2 ndc = clip.xy / clip.w;
    if (abs(ndc.x) > 1.0 || abs(ndc.y) > 1.0 || (at.w > 0.5 && ndc.y < 0.0)) {
      continue;
    }
    float z = ortho ? dot(o.xyz, a.xyz) : length(o.xyz - e.xyz);
    float bias = SHADOW_BIAS * (ortho ? a.w : a.w * length(o.xyz - e.xyz));
    int res = int(at.z + 0.5);
    ivec2 c = ivec2(floor((ndc * 0.5 + 0.5) * float(res)));
    ivec2 base = ivec2(at.xy + 0.5);
    float acc = 0.0;
    for (int dy = -1; dy <= 1; dy++) {
      for (int dx = -1; dx <= 1; dx++) {
        ivec2 q = clamp(c + ivec2(dx, dy), ivec2(0), ivec2(res - 1));
        acc += z <= texelFetch(atlas, base + q, 0).x + bias ? 1.0 : 0.0;
      }
    }
    return acc / 9.0;
  }
  return 1.0;
}

/* core/direct.irradiance: the irradiance on the receiver (x, normal nn) */
vec3 sample_irradiance(int i, vec3 x, vec3 nn, out vec3 l)
{
  vec4 r0 = sample_row(i, 0);
  vec4 r1 = sample_row(i, 1);
  vec4 r2 = sample_row(i, 2);
  vec4 r3 = sample_row(i, 3);
  int kind = int(r0.w + 0.5);
  vec3 axis = safe_normalize(r1.xyz, vec3(0.0, 0.0, -1.0));
  if (kind == 1) {
    l = -axis;
    return r2.rgb * max(dot(nn, l), 0.0);
  }
  vec3 d = r0.xyz - x;
  float r2d = dot(d, d);
  l = d * inversesqrt(max(r2d, FLT_MIN));
  if (kind == 0) {
    vec4 r4 = sample_row(i, 4);
    bool soft = r4.w > 0.5;
    float fall = 1.0;
    if (r3.y > 0.0) {   /* the cone mask over the light's cap */
      fall = spot_shape_mask(l, nn, r2d, r4.z, soft, axis, r3.x, r3.y);
    }
    vec2 fc = local_light_irradiance(max(r2d, 1e-12), dot(nn, l), r4.z, soft);
    return r2.rgb * (fall * fc.x * fc.y);
  }
  float ce = dot(-l, axis);
  float g = ce > 0.0 ? 1.0 : 0.0;
  if (r3.y > 0.0 && ce > 0.0) {   /* Cycles' spread (core/lights.spread_profile) */
    float tan_t = sqrt(max(1.0 - ce * ce, 0.0)) / ce;
    g = max((r3.x - tan_t) * r3.y, 0.0);
  }
  return r2.rgb * (max(ce, 0.0) * g * max(dot(nn, l), 0.0) / max(r2d, max(r1.w, 1e-12)));
}

/* the world's SH irradiance (core/direct.sh_irradiance): 9 texels of world_sh */
vec3 sh_irradiance(vec3 d)
{
  float b[9] = float[9](0.282095, 0.488603 * d.y, 0.488603 * d.z, 0.488603 * d.x, 1.092548 * d.x * d.y,
                        1.092548 * d.y * d.z, 0.315392 * (3.0 * d.z * d.z - 1.0), 1.092548 * d.x * d.z,
                        0.546274 * (d.x * d.x - d.y * d.y));
  vec3 e = vec3(0.0);
  for (int k = 0; k < 9; k++) {
    e += b[k] * texelFetch(world_sh, ivec2(k, 0), 0).rgb;
  }
  return max(e, vec3(0.0));
}


vec3 reflected_world(vec3 r, float alpha)
{
  float t = min(1.0, 2.0 * sqrt(alpha));
  return (1.0 - t) * world_lookup(r) + t * sh_irradiance(r) / M_PI_F;
}

void main()
{
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= size.x || px.y >= size.y) {
    return;
  }
  vec3 x, n, v;
  vec3 acc_d = vec3(0.0), acc_g = vec3(0.0);
  if (load_receiver(px, x, n, v)) {
    vec4 albedo = texelFetch(g_albedo, px, 0);
    vec4 spec = texelFetch(g_spec, px, 0);
    vec4 fr = texelFetch(g_fres, px, 0);
    float eta = texelFetch(g_pos, px, 0).w;
    float alpha = clamp(spec.w, ALPHA_MIN, 1.0);
    float alpha_c = clamp(texelFetch(g_nor, px, 0).w, ALPHA_MIN, 1.0);
    float front = dot(n, v) > 0.0 ? 1.0 : 0.0;
    for (int i = 0; i < n_samples; i++) {
      vec3 l;
      vec3 e = sample_irradiance(i, x, n, l) * front;
      if (!(max(e.r, max(e.g, e.b)) > 0.0)) {
        continue;
      }
      vec4 r4 = sample_row(i, 4);
      int count = int(r4.y + 0.5);
      if (count > 0) {
        e *= shadow_lookup(int(r4.x + 0.5), count, x, n);
      }
      vec4 r2 = sample_row(i, 2);
      vec4 r3 = sample_row(i, 3);
      acc_d += albedo.rgb * (1.0 / M_PI_F) * e * r2.w;
      vec3 h = safe_normalize(v + l, n);
      vec3 gl = spec.rgb * (ggx_brdf(n, v, l, alpha) * fresnel_ratio(fr, eta, dot(h, v)));
      if (albedo.w > 0.0) {
        gl += vec3(albedo.w * ggx_brdf(n, v, l, alpha_c));
      }
      acc_g += gl * e * r3.z;
    }
    if (has_world > 0) {
      float mu = clamp(dot(n, v), 0.0, 1.0);
      acc_d += albedo.rgb * sh_irradiance(n) / M_PI_F;
      if (mu > 0.0) {
        vec3 r = safe_normalize(2.0 * mu * n - v, n);
        vec3 gl = spec.rgb * lut_rmu(sqrt(alpha), mu).x * reflected_world(r, alpha);
        if (albedo.w > 0.0) {
          gl += albedo.w * lut_rmu(sqrt(alpha_c), mu).x * reflected_world(r, alpha_c);
        }
        acc_g += gl;
      }
    }
  }
  imageStore(out_diffuse, px, vec4(acc_d, 0.0));
  imageStore(out_glossy, px, vec4(acc_g, 0.0));
}
