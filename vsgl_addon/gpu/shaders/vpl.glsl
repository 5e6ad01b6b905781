/* Per-texel VPLs of one RSM face (core/vsgl.vpl_components with core/lights): incident flux,
 * the diffuse and glossy reflected powers with their scalar weights (RGB sums, §2.6), and the
 * glossy lobe as an axis with its Banerjee mean resultant length (§2.4). FLUX_FROM_TEXTURE = 1
 * reads flux and the direction to the light from textures (RSMs given as arrays); 0 computes them
 * from the light: light_params = (texel plane size 2tan(φ/2)/N, cos(spot/2), blend width, kind),
 * kind 0 point, 1 spot, 2 sun (light_rgb is then the flux per texel and face_axis the sun's
 * direction). */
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
  if (light_params.w > 1.5) {
    flux = light_rgb;
    to_light = -face_axis;
  }
  else {
    vec3 ray = safe_normalize(p4.xyz - light_pos, vec3(0.0, 0.0, 1.0));
    float c = dot(ray, face_axis);
    /* Δω = (2 tan(φ/2)/N)² c³ (core/lights.perspective_texel_solid_angle) */
    float omega = c > 0.0 ? light_params.x * light_params.x * c * c * c : 0.0;
    if (light_params.w > 0.5) {
      float s = clamp((c - light_params.y) / light_params.z, 0.0, 1.0);
      omega *= s * s * (3.0 - 2.0 * s);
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
