/* Per-texel VPLs of one RSM face (core/vsgl.vpl_components with core/lights): incident flux,
 * the diffuse and glossy reflected powers with their scalar weights (RGB sums, §2.6), and the
 * glossy lobe as an axis with its Banerjee mean resultant length (§2.4). FLUX_FROM_TEXTURE = 1
 * reads flux and the direction to the light from textures (RSMs given as arrays); 0 computes them
 * from the light: light_params = (texel plane size 2tan(φ/2)/N, cos(spot/2), blend width, kind),
 * kind 0 point, 1 spot (emit_right.xy: radius and soft falloff), 2 sun (light_rgb is then the flux
 * per texel, face_axis the sun's direction and emit_right the texel rectangle whose share it drops:
 * core/lights.hole_weight), 3 an area piece (light_rgb = L·A, emit_axis its normal, light_params.yz its spread
 * (tan(s/2), k), y < 0 for none: core/lights.area_texel_flux). */
/* E/L at x (normal n) from the rectangle (centre c, half sides along r and u), clipped to x's
 * upper hemisphere: Lambert's formula (core/lights.polygon_irradiance) */
float rect_irradiance(vec3 x, vec3 n, vec3 c, vec3 r, vec3 u)
{
  vec3 v[4] = vec3[4](c - r - u - x, c + r - u - x, c + r + u - x, c - r + u - x);
  vec3 q[8];
  int m = 0;
  for (int i = 0; i < 4; i++) {
    vec3 a = v[i], b = v[(i + 1) % 4];
    float sa = dot(a, n), sb = dot(b, n);
    if (sa > 0.0) {
      q[m++] = a;
    }
    if ((sa > 0.0) != (sb > 0.0)) {
      q[m++] = a + (sa / (sa - sb)) * (b - a);
    }
  }
  if (m < 3) {
    return 0.0;
  }
  float e = 0.0;
  for (int j = 0; j < m; j++) {
    vec3 a = normalize(q[j]), b = normalize(q[(j + 1) % m]);
    vec3 cr = cross(a, b);
    float l = length(cr);
    if (l > 1e-12) {
      e += acos(clamp(dot(a, b), -1.0, 1.0)) * dot(cr, n) / l;
    }
  }
  return 0.5 * abs(e);
}

void main()
{
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= size.x || px.y >= size.y) {
    return;
  }
  vec4 p4 = texelFetch(r_pos, px, 0);
  vec3 n = safe_normalize(texelFetch(r_nor, px, 0).xyz, vec3(0.0, 0.0, 1.0));
  vec3 albedo = texelFetch(r_albedo, px, 0).rgb;
  vec4 spec = texelFetch(r_spec, px, 0);
  vec3 flux = vec3(0.0);
  vec3 to_light = vec3(0.0, 0.0, 1.0);
  bool valid = p4.w > 0.5;
#if FLUX_FROM_TEXTURE
  flux = texelFetch(r_flux, px, 0).rgb;
  to_light = safe_normalize(texelFetch(r_tolight, px, 0).xyz, vec3(0.0, 0.0, 1.0));
#else
  if (abs(light_params.w - 2.0) < 0.5) {
    /* 1 − |texel ∩ hole| (an empty rectangle where there is none) */
    vec2 over = clamp(min(vec2(px) + 1.0, emit_right.zw) - max(vec2(px), emit_right.xy), 0.0, 1.0);
    flux = light_rgb * (1.0 - over.x * over.y);
    to_light = -face_axis;
  }
  else {
    vec3 ray = safe_normalize(p4.xyz - light_pos, vec3(0.0, 0.0, 1.0));
    float c = dot(ray, face_axis);
    /* Δω = (2 tan(φ/2)/N)² c³ (core/lights.perspective_texel_solid_angle) */
    float omega = c > 0.0 ? light_params.x * light_params.x * c * c * c : 0.0;
    if (light_params.w > 2.5) {
      float ce = dot(ray, emit_axis.xyz);
      if (light_params.y < 0.0 && emit_right.w > 0.0) {
        /* spread π: L·E·dA, E the rectangle's irradiance, dA = Δω·d²/cos θ_x from the eye
         * (core/lights.near_field_flux) */
        vec3 d = p4.xyz - light_pos;
        float d2 = max(dot(d, d), 1e-30);
        float area = 4.0 * emit_right.w * emit_axis.w;
        float cos_x = max(-dot(ray, n), 1e-3);
        vec3 r = emit_right.xyz * emit_right.w, u = cross(emit_axis.xyz, emit_right.xyz) * emit_axis.w;
        float height = dot(p4.xyz - emit_centre, emit_axis.xyz);
        float e_poly = height > 0.0 ? rect_irradiance(p4.xyz, n, emit_centre, r, u) : 0.0;
        omega *= e_poly * d2 / (cos_x * area);
        if (light_params.z > 0.5) {
          /* an opaque emitter's contact shadow (CONTACT_SHADOW 0.25 of its size) */
          float w = clamp(2.0 - 2.0 * abs(height) / (0.5 * max(emit_right.w, emit_axis.w)), 0.0, 1.0);
          omega *= clamp(1.0 - w * e_poly / M_PI_F, 0.0, 1.0);
        }
        ray = safe_normalize(p4.xyz - emit_centre, ray);   /* to_light: the rectangle's centre */
      }
      else {
        /* I(θ) = L·A·cos θ·g(θ), g = max((tan(s/2) − tan θ)·k, 0) (Cycles area.h) */
        float g = ce > 0.0 ? 1.0 : 0.0;
        if (ce > 0.0 && light_params.y >= 0.0) {
          float tan_t = sqrt(max(1.0 - ce * ce, 0.0)) / ce;
          g = max((light_params.y - tan_t) * light_params.z, 0.0);
        }
        omega *= max(ce, 0.0) * g;
      }
    }
    else {
      float mask = 1.0;
      if (light_params.w > 0.5) {
        float s = clamp((c - light_params.y) / light_params.z, 0.0, 1.0);
        mask = s * s * (3.0 - 2.0 * s);
      }
      float radius = emit_right.x;
      if (radius > 0.0) {
        /* a sphere or facing disk of radius r: E(x)·dA, dA = Δω·d²/|cos θ_x|
         * (core/lights.local_light_texel_flux) */
        vec3 d = light_pos - p4.xyz;
        float d2 = max(dot(d, d), 1e-24);
        bool soft = emit_right.y > 0.5;
        vec3 facing = dot(n, -ray) < 0.0 ? -n : n;
        float cos_x = dot(facing, -ray);
        vec2 fc = local_light_irradiance(d2, cos_x, radius, soft);
        if (light_params.w > 0.5) {
          mask = spot_shape_mask(-ray, facing, d2, radius, soft, face_axis, light_params.y, light_params.z);
        }
        float grazing = max(cos_x, min(sqrt(omega), fc.y));
        omega *= fc.y > 0.0 ? fc.x * d2 * fc.y / max(grazing, 1e-30) : 0.0;
      }
      omega *= mask;
    }
    flux = omega * light_rgb;
    to_light = -ray;
  }
#endif
  vec3 pd = valid ? albedo * flux : vec3(0.0);
  vec3 ps = valid ? spec.rgb * flux : vec3(0.0);
  vec3 axis;
  float eta;
  vpl_glossy_lobe(n, to_light, clamp(spec.w, ALPHA_MIN, 1.0), axis, eta);
  imageStore(vpl_d, px, vec4(pd, pd.r + pd.g + pd.b));
  imageStore(vpl_s, px, vec4(ps, ps.r + ps.g + ps.b));
  imageStore(vpl_lobe, px, vec4(axis, banerjee_mean_length(eta)));
}
