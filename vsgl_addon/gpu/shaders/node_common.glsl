/* The compiled materials' toolbox (scene/nodes/compiler.py): the Bsdf a material returns, the
 * closures' blends, the implicit conversions and the geometry a node tree reads.
 *
 * Globals the raster's fragment shader sets before it calls vsgl_material():
 *   g_P  world position (the local position + the frame's origin), g_N interpolated shading normal (unit, turned to the eye),
 *   g_Ng true (face) normal, g_I unit direction to the eye, g_back 1 on a back face, g_obj the
 *   object's row in the object table `objects` (gpu/raster.py OBJECT_TEXELS). */

vec3 g_P;
/* offsets of the UV maps and attributes at a bump's offset shading points (0 at the point) */
vec2 g_duv0;
vec2 g_duv1;
vec4 g_dcol0;
vec4 g_dcol1;
vec3 g_N;
/* 1 on an RSM face (a lit surface that bounces light), 0 for the camera; the eye's distance */
float g_rsm;
float g_ray_length;
vec3 g_Ng;
vec3 g_I;
float g_back;
int g_obj;

/* The BSDF parameters of the raster's material targets (core/principled.Principled). weight
 * scales the whole closure (a Mix Shader with an Emission or nothing: the part that reflects). */
struct Bsdf {
  vec3 base;
  float metallic;
  vec3 tint;
  float roughness;
  float ior;              /* adjusted by Specular IOR Level; 1 = no dielectric specular */
  float coat_weight;
  float coat_roughness;
  float coat_ior;
  vec3 coat_tint;
  float weight;
  vec3 normal;            /* world shading normal */
  vec3 emission;          /* emitted radiance, W/(m²·sr) (not scaled by weight: a light source) */
};

/* colour → float: the luminance of Blender 5.0's default working space, Linear Rec. 709 (the
 * coefficients Cycles gets from OCIO, measured through its RGB to BW node) */
float node_luminance(vec3 c)
{
  return dot(c, vec3(0.21263912, 0.71516913, 0.07219276));
}

/* vector → float: the mean of the components (Cycles svm_node_convert, NODE_CONVERT_VF) */
float node_vector_mean(vec3 v)
{
  return (v.x + v.y + v.z) * (1.0 / 3.0);
}

float node_safe_divide(float a, float b)
{
  return b != 0.0 ? a / b : 0.0;
}

vec3 node_safe_normalize(vec3 v)
{
  float l = dot(v, v);
  return l > 0.0 ? v * inversesqrt(l) : vec3(0.0);
}

/* the IOR the dielectric Fresnel gets for a Specular IOR Level (core/principled.adjusted_ior,
 * Cycles closure.h 411–420): F0 = F0(ior)·2·level (≤ 0.99), η' = (1 + √F0)/(1 − √F0) */
float node_adjusted_ior(float ior, float level)
{
  ior = max(ior, 1.0);
  level = max(level, 0.0);
  if (level == 0.5) {
    return ior;
  }
  float f0 = (ior - 1.0) / (ior + 1.0);
  f0 = min(f0 * f0 * 2.0 * level, 0.99);
  float sq = sqrt(f0);
  return (1.0 + sq) / (1.0 - sq);
}

/* a shader socket's input normal: unlinked (0) = the interpolated shading normal */
vec3 node_normal_or_default(vec3 n)
{
  vec3 u = node_safe_normalize(n);
  return dot(u, u) > 0.0 ? u : g_N;
}

Bsdf bsdf_principled(vec3 base, float metallic, float roughness, float ior, float level, vec3 tint,
                     float coat_weight, float coat_roughness, float coat_ior, vec3 coat_tint, vec3 normal)
{
  Bsdf b;
  b.base = max(base, vec3(0.0));
  b.metallic = clamp(metallic, 0.0, 1.0);
  b.tint = max(tint, vec3(0.0));
  b.roughness = clamp(roughness, 0.0, 1.0);
  b.ior = node_adjusted_ior(ior, level);
  b.coat_weight = clamp(coat_weight, 0.0, 1.0);
  b.coat_roughness = clamp(coat_roughness, 0.0, 1.0);
  b.coat_ior = max(coat_ior, 1.0);
  b.coat_tint = max(coat_tint, vec3(0.0));
  b.weight = 1.0;
  b.normal = node_normal_or_default(normal);
  b.emission = vec3(0.0);
  return b;
}

/* a Principled BSDF of Specular IOR Level 0.5 without coat (Diffuse, Glossy, Metallic, viewport
 * colours): base, metallic, roughness, IOR (1: no dielectric specular), specular tint, normal */
Bsdf bsdf_plain(vec3 base, float metallic, float roughness, float ior, vec3 tint, vec3 normal)
{
  return bsdf_principled(base, metallic, roughness, ior, 0.5, tint, 0.0, 0.03, 1.5, vec3(1.0), normal);
}

/* nothing (an unlinked Surface or shader socket): reflects nothing */
Bsdf bsdf_none()
{
  Bsdf b = bsdf_plain(vec3(0.0), 0.0, 0.5, 1.0, vec3(1.0), vec3(0.0));
  b.weight = 0.0;
  return b;
}

/* an Emission shader: reflects nothing; emits radiance Color·Strength W/(m²·sr) on both sides
 * (Cycles' emission closure; an emissive patch, frame/emitters.py) */
Bsdf bsdf_emission(vec3 color, float strength)
{
  Bsdf b = bsdf_none();
  b.emission = max(color, vec3(0.0)) * max(strength, 0.0);
  return b;
}

/* w_a·a + w_b·b: the weights add, every parameter is their weighted mean (an approximation of
 * a sum of closures by one Principled BSDF: exact when both are the same closure, or one of them
 * reflects nothing) */
Bsdf bsdf_blend(Bsdf a, float wa, Bsdf b, float wb)
{
  /* emission adds with the mix's own factors, whatever either side reflects */
  vec3 emission = wa * a.emission + wb * b.emission;
  wa *= max(a.weight, 0.0);
  wb *= max(b.weight, 0.0);
  float w = wa + wb;
  if (!(w > 0.0)) {
    Bsdf o = a;
    o.weight = 0.0;
    o.emission = emission;
    return o;
  }
  float fa = wa / w, fb = wb / w;
  Bsdf o;
  o.base = fa * a.base + fb * b.base;
  o.metallic = fa * a.metallic + fb * b.metallic;
  o.tint = fa * a.tint + fb * b.tint;
  o.roughness = fa * a.roughness + fb * b.roughness;
  o.ior = fa * a.ior + fb * b.ior;
  o.coat_weight = fa * a.coat_weight + fb * b.coat_weight;
  o.coat_roughness = fa * a.coat_roughness + fb * b.coat_roughness;
  o.coat_ior = fa * a.coat_ior + fb * b.coat_ior;
  o.coat_tint = fa * a.coat_tint + fb * b.coat_tint;
  o.weight = w;
  vec3 n = node_safe_normalize(fa * a.normal + fb * b.normal);
  o.normal = dot(n, n) > 0.0 ? n : g_N;
  o.emission = emission;
  return o;
}

Bsdf bsdf_mix(Bsdf a, Bsdf b, float f)
{
  f = clamp(f, 0.0, 1.0);
  return bsdf_blend(a, 1.0 - f, b, f);
}

Bsdf bsdf_add(Bsdf a, Bsdf b)
{
  return bsdf_blend(a, 1.0, b, 1.0);
}

/* ---- the object table: OBJECT_TEXELS texels per object row (gpu/raster.py object_table) ---- */
vec4 node_object_texel(int i)
{
  return texelFetch(objects, ivec2(i, g_obj), 0);
}

/* a world point → object space */
vec3 node_to_object(vec3 p)
{
  vec4 h = vec4(p, 1.0);
  return vec3(dot(node_object_texel(0), h), dot(node_object_texel(1), h), dot(node_object_texel(2), h));
}

/* a world direction → object space (the linear part of the world → object matrix) */
vec3 node_direction_to_object(vec3 d)
{
  return vec3(dot(node_object_texel(0).xyz, d), dot(node_object_texel(1).xyz, d), dot(node_object_texel(2).xyz, d));
}

/* a world normal → object space: n_o = Mᵀ n_w, M the object → world linear part (rows 3–5) */
vec3 node_normal_to_object(vec3 n)
{
  return node_safe_normalize(node_object_texel(3).xyz * n.x + node_object_texel(4).xyz * n.y +
                             node_object_texel(5).xyz * n.z);
}

/* an object-space normal → world: n_w = M⁻ᵀ n_o (M⁻¹ is rows 0–2) */
vec3 node_normal_to_world(vec3 n)
{
  return node_safe_normalize(node_object_texel(0).xyz * n.x + node_object_texel(1).xyz * n.y +
                             node_object_texel(2).xyz * n.z);
}

/* an object-space direction → world (rows 3–5: the object → world linear part) */
vec3 node_direction_to_world(vec3 d)
{
  return vec3(dot(node_object_texel(3).xyz, d), dot(node_object_texel(4).xyz, d), dot(node_object_texel(5).xyz, d));
}

/* Texture Coordinate › Generated: object coordinates in the mesh's texture space [0, 1]³ */
vec3 node_generated()
{
  vec3 o = node_to_object(g_P);
  vec4 loc = node_object_texel(8);
  vec4 size = node_object_texel(9);
  vec3 s = vec3(size.x != 0.0 ? size.x : 1.0, size.y != 0.0 ? size.y : 1.0, size.z != 0.0 ? size.z : 1.0);
  return (o - loc.xyz) / (2.0 * s) + 0.5;
}

/* Geometry › Tangent (and the Principled's default): Blender's radial tangent about the object's
 * Z axis through the texture space, orthogonalised against the shading normal */
vec3 node_default_tangent()
{
  vec3 p = node_generated() - 0.5;
  vec3 t = node_direction_to_world(vec3(-p.y, p.x, 0.0));
  t = t - dot(t, g_N) * g_N;
  vec3 u = node_safe_normalize(t);
  return dot(u, u) > 0.0 ? u : node_safe_normalize(cross(g_N, vec3(0.0, 0.0, 1.0)));
}
