/* Image Texture lookups (scene/nodes/image.py): texel fetches with the node's extension and
 * interpolation, so Repeat / Extend / Clip / Mirror and Closest / Linear / Cubic behave as in
 * Cycles (kernel/device/cpu/image.h: pixel centres at (i + 0.5)/size, Clip reads transparent black
 * texels outside the image, so its edge fades over the filter's width, Cubic is the uniform cubic B-spline). */

int node_image_wrap(int i, int n, int ext, out bool outside)
{
  outside = false;
  if (ext == 0) {                       /* Repeat */
    int m = i % n;
    return m < 0 ? m + n : m;
  }
  if (ext == 3) {                       /* Mirror: period 2n */
    int m = i % (2 * n);
    m = m < 0 ? m + 2 * n : m;
    return m < n ? m : 2 * n - 1 - m;
  }
  if (ext == 2 && (i < 0 || i >= n)) {  /* Clip */
    outside = true;
  }
  return clamp(i, 0, n - 1);            /* Extend */
}

vec4 node_image_texel(sampler2D tex, ivec2 p, int ext)
{
  ivec2 size = textureSize(tex, 0);
  bool ox, oy;
  int x = node_image_wrap(p.x, size.x, ext, ox);
  int y = node_image_wrap(p.y, size.y, ext, oy);
  return (ox || oy) ? vec4(0.0) : texelFetch(tex, ivec2(x, y), 0);
}

/* uniform cubic B-spline weights of the four texels around a fraction t */
vec4 node_image_bspline(float t)
{
  float s = 1.0 - t;
  return vec4(s * s * s, 3.0 * t * t * t - 6.0 * t * t + 4.0, -3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0,
              t * t * t) / 6.0;
}

vec4 node_image_sample(sampler2D tex, vec2 uv, int interp, int ext)
{
  vec2 size = vec2(textureSize(tex, 0));
  vec2 x = uv * size;
  if (interp == 0) {
    return node_image_texel(tex, ivec2(floor(x)), ext);
  }
  x -= 0.5;
  vec2 i = floor(x);
  vec2 f = x - i;
  ivec2 p = ivec2(i);
  if (interp == 1) {
    vec4 a = mix(node_image_texel(tex, p, ext), node_image_texel(tex, p + ivec2(1, 0), ext), f.x);
    vec4 b = mix(node_image_texel(tex, p + ivec2(0, 1), ext), node_image_texel(tex, p + ivec2(1, 1), ext), f.x);
    return mix(a, b, f.y);
  }
  vec4 wx = node_image_bspline(f.x);
  vec4 wy = node_image_bspline(f.y);
  vec4 acc = vec4(0.0);
  for (int dy = 0; dy < 4; dy++) {
    vec4 row = vec4(0.0);
    for (int dx = 0; dx < 4; dx++) {
      row += wx[dx] * node_image_texel(tex, p + ivec2(dx - 1, dy - 1), ext);
    }
    acc += wy[dy] * row;
  }
  return acc;
}

/* straight colour from the associated one where the Alpha output is used, then the sRGB decode
 * of 8-bit sRGB images, which (as Cycles' NODE_IMAGE_COMPRESS_AS_SRGB) are interpolated in sRGB */
vec4 node_image_finish(vec4 c, bool unassociate, bool srgb)
{
  if (unassociate && c.a != 1.0 && c.a != 0.0) {
    c = vec4(c.rgb / c.a, c.a);
  }
  if (srgb) {
    vec3 lo = c.rgb / 12.92;
    vec3 hi = pow(max((c.rgb + 0.055) / 1.055, vec3(0.0)), vec3(2.4));
    c.rgb = mix(hi, lo, vec3(lessThan(c.rgb, vec3(0.04045))));
  }
  return c;
}

/* Sphere and Tube projections of a coordinate in [0, 1]³ about the centre (Cycles' map_to_sphere
 * / map_to_tube on co·2 − 1) */
vec3 node_image_sphere_map(vec3 co)
{
  vec3 d = co * 2.0 - 1.0;
  float l = length(d);
  if (l <= 0.0) {
    return vec3(0.0);
  }
  float u = (d.x != 0.0 || d.y != 0.0) ? (1.0 - atan(d.x, d.y) / 3.141592653589793) / 2.0 : 0.0;
  float v = 1.0 - acos(clamp(d.z / l, -1.0, 1.0)) / 3.141592653589793;
  return vec3(u, v, 0.0);
}

vec3 node_image_tube_map(vec3 co)
{
  vec3 d = co * 2.0 - 1.0;
  float l = sqrt(d.x * d.x + d.y * d.y);
  float u = l > 0.0 ? (1.0 - atan(d.x / l, d.y / l) / 3.141592653589793) / 2.0 : 0.0;
  return vec3(u, (d.z + 1.0) / 2.0, 0.0);
}

/* Box projection weights (Cycles svm_node_tex_image_box): the normalised |n| as barycentric
 * coordinates of a triangle whose corners are the three faces; near a corner one face, along an
 * edge a linear ramp of width `blend` between two, in the middle a blend of all three. */
vec3 node_image_box_weights(vec3 a, float blend)
{
  float lim = 0.5 * (1.0 + blend);
  /* a single face where its component beats both others by the limit */
  for (int i = 0; i < 3; i++) {
    float ai = a[i], aj = a[(i + 1) % 3], ak = a[(i + 2) % 3];
    if (ai > lim * (ai + aj) && ai > lim * (ai + ak)) {
      vec3 w = vec3(0.0);
      w[i] = 1.0;
      return w;
    }
  }
  if (!(blend > 0.0)) {
    return vec3(1.0, 0.0, 0.0);
  }
  /* two faces, the third component small: (x, y), then (y, z), then (x, z) as Cycles tests them */
  ivec3 pairs[3] = ivec3[3](ivec3(0, 1, 2), ivec3(1, 2, 0), ivec3(0, 2, 1));
  for (int p = 0; p < 3; p++) {
    int i = pairs[p].x, j = pairs[p].y, k = pairs[p].z;
    if (a[k] < (1.0 - lim) * (a[i] + a[j])) {
      vec3 w = vec3(0.0);
      w[i] = clamp((a[i] / (a[i] + a[j]) - 0.5 * (1.0 - blend)) / blend, 0.0, 1.0);
      w[j] = 1.0 - w[i];
      return w;
    }
  }
  return ((2.0 - lim) * a + (lim - 1.0)) / (2.0 * lim - 1.0);
}

vec4 node_image_box(sampler2D tex, vec3 co, vec3 n, float blend, int interp, int ext)
{
  vec3 a = abs(n);
  a /= max(a.x + a.y + a.z, 1e-12);
  vec3 w = node_image_box_weights(a, blend);
  /* each face's (u, v), mirrored on the side where the image would read flipped */
  vec4 c = vec4(0.0);
  if (w.x > 0.0) {
    c += w.x * node_image_sample(tex, vec2(n.x < 0.0 ? 1.0 - co.y : co.y, co.z), interp, ext);
  }
  if (w.y > 0.0) {
    c += w.y * node_image_sample(tex, vec2(n.y > 0.0 ? 1.0 - co.x : co.x, co.z), interp, ext);
  }
  if (w.z > 0.0) {
    c += w.z * node_image_sample(tex, vec2(n.z > 0.0 ? 1.0 - co.y : co.y, co.x), interp, ext);
  }
  return c;
}
