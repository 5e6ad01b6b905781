/* Procedural texture nodes (scene/nodes/procedural.py): Noise, Voronoi, Wave, Checker, Brick,
 * Gradient, Magic and White Noise, written to reproduce Blender 5's Cycles (CPU) results.
 *
 * The behaviour matched is that of intern/cycles/util/hash.h (Jenkins lookup3 hashes of float
 * bits, PCG hashes of integer Voronoi cells) and intern/cycles/kernel/svm/{noise,fractal_noise,
 * noisetex,voronoi,wave,checker,brick,gradient,magic,white_noise}.h (the Voronoi cell search as
 * in Blender 5's source/blender/gpu/shaders/material/gpu_shader_material_voronoi.glsl: integer
 * cells, Smooth F1 starting from the first cell). The code is our own; it keeps Cycles' order
 * of floating-point operations wherever that decides a result (cell searches, fmod, mixes,
 * float4 / float as a multiply by the reciprocal) so that float32 GLSL agrees to rounding with
 * Cycles' float32 C++ (tests/blender/test_node_textures.py: ≤ 2e-5 at Cycles' coordinates).
 * Where it differs: sin/cos/atan/pow of the GPU against the C library (≤ 1e-6 on llvmpipe; Wave
 * and Magic at a Scale of hundreds reach ≈ 5e-4), and ulp-level differences in a few operations
 * (the compilers' contraction or ordering of a mix, not pinned down) that a distortion or many
 * octaves amplify to ≤ 2e-5.
 *
 * Points of every dimension are carried as vec4 with an int `dim` (1–4): unused components are
 * 0 and are never hashed, so one implementation serves the four variants (a literal dim folds
 * away when the compiler inlines). GLSL inlines every call: the noise is sampled at as few call
 * sites as possible (one per fractal, one per distortion), which keeps a material's shader small
 * (a Noise compiles in ≈ 0.1 s on llvmpipe instead of ≈ 2 s). */

/* `precise` (no contraction into a fused multiply-add) where an ulp matters; Blender defines
 * GPU_OPENGL / GPU_VULKAN for the backends whose GLSL has the qualifier (Metal's does not) */
#if defined(GPU_OPENGL) || defined(GPU_VULKAN)
#  define NODE_TEX_PRECISE precise
#else
#  define NODE_TEX_PRECISE
#endif

/* ---- hashing (util/hash.h) ------------------------------------------------------------------ */

uint node_tex_rot(uint x, int k)
{
  return (x << uint(k)) | (x >> uint(32 - k));
}

/* lookup3's final() mixing of (a, b, c); the result is c */
uint node_tex_final(uint a, uint b, uint c)
{
  c ^= b; c -= node_tex_rot(b, 14);
  a ^= c; a -= node_tex_rot(c, 11);
  b ^= a; b -= node_tex_rot(a, 25);
  c ^= b; c -= node_tex_rot(b, 16);
  a ^= c; a -= node_tex_rot(c, 4);
  b ^= a; b -= node_tex_rot(a, 14);
  c ^= b; c -= node_tex_rot(b, 24);
  return c;
}

uint node_tex_hash1(uint kx)
{
  uint s = 0xdeadbeefu + (1u << 2) + 13u;
  return node_tex_final(s + kx, s, s);
}

uint node_tex_hash2(uint kx, uint ky)
{
  uint s = 0xdeadbeefu + (2u << 2) + 13u;
  return node_tex_final(s + kx, s + ky, s);
}

uint node_tex_hash3(uint kx, uint ky, uint kz)
{
  uint s = 0xdeadbeefu + (3u << 2) + 13u;
  return node_tex_final(s + kx, s + ky, s + kz);
}

uint node_tex_hash4(uint kx, uint ky, uint kz, uint kw)
{
  uint s = 0xdeadbeefu + (4u << 2) + 13u;
  uint a = s + kx, b = s + ky, c = s + kz;
  /* lookup3's mix() */
  a -= c; a ^= node_tex_rot(c, 4); c += b;
  b -= a; b ^= node_tex_rot(a, 6); a += c;
  c -= b; c ^= node_tex_rot(b, 8); b += a;
  a -= c; a ^= node_tex_rot(c, 16); c += b;
  b -= a; b ^= node_tex_rot(a, 19); a += c;
  c -= b; c ^= node_tex_rot(b, 4); b += a;
  return node_tex_final(a + kw, b, c);
}

/* uint → [0, 1]: Cycles' uint_to_float_incl multiplies by 1/(float)0xFFFFFFFF = 2⁻³² */
float node_tex_unit(uint n)
{
  return float(n) * 2.3283064365386963e-10;
}

float node_tex_hashf1(float k)
{
  return node_tex_unit(node_tex_hash1(floatBitsToUint(k)));
}

float node_tex_hashf2(float kx, float ky)
{
  return node_tex_unit(node_tex_hash2(floatBitsToUint(kx), floatBitsToUint(ky)));
}

float node_tex_hashf3(float kx, float ky, float kz)
{
  return node_tex_unit(node_tex_hash3(floatBitsToUint(kx), floatBitsToUint(ky), floatBitsToUint(kz)));
}

float node_tex_hashf4(vec4 k)
{
  return node_tex_unit(node_tex_hash4(floatBitsToUint(k.x), floatBitsToUint(k.y), floatBitsToUint(k.z),
                                      floatBitsToUint(k.w)));
}

/* PCG 2D/3D/4D integer hashes in their signed-integer form (util/hash.h hash_pcg{2,3,4}d_i,
 * from Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 2020); GLSL's int arithmetic
 * wraps like the C++ (two's complement, arithmetic shift) */
ivec2 node_tex_pcg2(ivec2 v)
{
  v = v * 1664525 + 1013904223;
  v.x += v.y * 1664525;
  v.y += v.x * 1664525;
  v = v ^ (v >> 16);
  v.x += v.y * 1664525;
  v.y += v.x * 1664525;
  return v & 0x7FFFFFFF;
}

ivec3 node_tex_pcg3(ivec3 v)
{
  v = v * 1664525 + 1013904223;
  v.x += v.y * v.z;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  v = v ^ (v >> 16);
  v.x += v.y * v.z;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  return v & 0x7FFFFFFF;
}

ivec4 node_tex_pcg4(ivec4 v)
{
  v = v * 1664525 + 1013904223;
  v.x += v.y * v.w;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  v.w += v.y * v.z;
  v = v ^ (v >> 16);
  v.x += v.y * v.w;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  v.w += v.y * v.z;
  return v & 0x7FFFFFFF;
}

/* a Voronoi cell's feature point offset in [0, 1]^dim. Blender 5 hashes the integer cell of a
 * 2D–4D Voronoi with PCG (hash_int{2,3,4}_to_float{2,3,4}: h / 2³¹) and the float cell of a 1D
 * one with lookup3 (hash_float_to_float); `fcell` is the float cell, `icell` the integer one. */
vec4 node_tex_cell_point(float fcell, ivec4 icell, int dim)
{
  const float s = 4.656612873077393e-10;   /* 1 / (float)0x7FFFFFFF = 2⁻³¹ */
  if (dim == 1) {
    return vec4(node_tex_hashf1(fcell), 0.0, 0.0, 0.0);
  }
  if (dim == 2) {
    return vec4(vec2(node_tex_pcg2(icell.xy)) * s, 0.0, 0.0);
  }
  if (dim == 3) {
    return vec4(vec3(node_tex_pcg3(icell.xyz)) * s, 0.0);
  }
  return vec4(node_tex_pcg4(icell)) * s;
}

/* a Voronoi cell's colour (hash_float_to_float3; hash_int2_to_float3 hashes (x, y, 0); 3D and
 * 4D reuse the point's hash) */
vec3 node_tex_cell_color(float fcell, ivec4 icell, int dim)
{
  if (dim == 1) {
    return vec3(node_tex_hashf1(fcell), node_tex_hashf2(fcell, 1.0), node_tex_hashf2(fcell, 2.0));
  }
  if (dim == 2) {
    return vec3(node_tex_pcg3(ivec3(icell.xy, 0))) * 4.656612873077393e-10;
  }
  return node_tex_cell_point(fcell, icell, dim).xyz;
}

/* Cycles' mix(a, b, t) = a + t (b − a) (GLSL's mix may round differently) */
float node_tex_lerp(float a, float b, float t)
{
  return a + t * (b - a);
}

vec3 node_tex_lerp3(vec3 a, vec3 b, float t)
{
  return a + t * (b - a);
}

vec4 node_tex_lerp4(vec4 a, vec4 b, float t)
{
  return a + t * (b - a);
}

/* C fmodf (sign of x, |r| < |y|), exact like the C library's: fma gives x − q·y rounded once */
float node_tex_fmod(float x, float y)
{
  if (abs(x) < abs(y)) {
    return x;
  }
  float q = trunc(x / y);
  float r = fma(-q, y, x);
  /* x / y rounded up to the next integer: one step back */
  if (x >= 0.0 ? r < 0.0 : r > 0.0) {
    r += x >= 0.0 ? abs(y) : -abs(y);
  }
  return r;
}

/* ---- Perlin noise (svm/noise.h) ------------------------------------------------------------ */

float node_tex_fade(float t)
{
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

float node_tex_grad1(uint hash, float x)
{
  int h = int(hash & 15u);
  float g = float(1 + (h & 7));
  return ((h & 8) != 0 ? -g : g) * x;
}

float node_tex_grad2(uint hash, float x, float y)
{
  int h = int(hash & 7u);
  float u = h < 4 ? x : y;
  float v = 2.0 * (h < 4 ? y : x);
  return ((h & 1) != 0 ? -u : u) + ((h & 2) != 0 ? -v : v);
}

float node_tex_grad3(uint hash, float x, float y, float z)
{
  int h = int(hash & 15u);
  float u = h < 8 ? x : y;
  float vt = (h == 12 || h == 14) ? x : z;
  float v = h < 4 ? y : vt;
  return ((h & 1) != 0 ? -u : u) + ((h & 2) != 0 ? -v : v);
}

float node_tex_grad4(uint hash, float x, float y, float z, float w)
{
  int h = int(hash & 31u);
  float u = h < 24 ? x : y;
  float v = h < 16 ? y : z;
  float s = h < 8 ? z : w;
  return ((h & 1) != 0 ? -u : u) + ((h & 2) != 0 ? -v : v) + ((h & 4) != 0 ? -s : s);
}

float node_tex_perlin1(float x)
{
  float fl = floor(x);
  uint X = uint(int(fl));
  float fx = x - fl;
  return node_tex_lerp(node_tex_grad1(node_tex_hash1(X), fx), node_tex_grad1(node_tex_hash1(X + 1u), fx - 1.0),
                       node_tex_fade(fx));
}

float node_tex_perlin2(vec2 p)
{
  vec2 fl = floor(p);
  uint X = uint(int(fl.x)), Y = uint(int(fl.y));
  vec2 f = p - fl;
  float u = node_tex_fade(f.x), v = node_tex_fade(f.y);
  float g00 = node_tex_grad2(node_tex_hash2(X, Y), f.x, f.y);
  float g10 = node_tex_grad2(node_tex_hash2(X + 1u, Y), f.x - 1.0, f.y);
  float g01 = node_tex_grad2(node_tex_hash2(X, Y + 1u), f.x, f.y - 1.0);
  float g11 = node_tex_grad2(node_tex_hash2(X + 1u, Y + 1u), f.x - 1.0, f.y - 1.0);
  return node_tex_lerp(node_tex_lerp(g00, g10, u), node_tex_lerp(g01, g11, u), v);
}

/* trilinear mix of the 8 corner gradients of the unit cube at corner (X, Y, Z) + offset bits */
float node_tex_perlin3(vec3 p)
{
  vec3 fl = floor(p);
  uint X = uint(int(fl.x)), Y = uint(int(fl.y)), Z = uint(int(fl.z));
  vec3 f = p - fl;
  vec3 g = f - 1.0;
  float u = node_tex_fade(f.x), v = node_tex_fade(f.y), w = node_tex_fade(f.z);
  float c000 = node_tex_grad3(node_tex_hash3(X, Y, Z), f.x, f.y, f.z);
  float c100 = node_tex_grad3(node_tex_hash3(X + 1u, Y, Z), g.x, f.y, f.z);
  float c010 = node_tex_grad3(node_tex_hash3(X, Y + 1u, Z), f.x, g.y, f.z);
  float c110 = node_tex_grad3(node_tex_hash3(X + 1u, Y + 1u, Z), g.x, g.y, f.z);
  float c001 = node_tex_grad3(node_tex_hash3(X, Y, Z + 1u), f.x, f.y, g.z);
  float c101 = node_tex_grad3(node_tex_hash3(X + 1u, Y, Z + 1u), g.x, f.y, g.z);
  float c011 = node_tex_grad3(node_tex_hash3(X, Y + 1u, Z + 1u), f.x, g.y, g.z);
  float c111 = node_tex_grad3(node_tex_hash3(X + 1u, Y + 1u, Z + 1u), g.x, g.y, g.z);
  float z0 = node_tex_lerp(node_tex_lerp(c000, c100, u), node_tex_lerp(c010, c110, u), v);
  float z1 = node_tex_lerp(node_tex_lerp(c001, c101, u), node_tex_lerp(c011, c111, u), v);
  return node_tex_lerp(z0, z1, w);
}

float node_tex_perlin4(vec4 p)
{
  vec4 fl = floor(p);
  uvec4 I = uvec4(ivec4(fl));
  vec4 f = p - fl;
  vec4 fade = vec4(node_tex_fade(f.x), node_tex_fade(f.y), node_tex_fade(f.z), node_tex_fade(f.w));
  float w_mix[2];
  for (int l = 0; l < 2; l++) {
    float z_mix[2];
    for (int k = 0; k < 2; k++) {
      float y_mix[2];
      for (int j = 0; j < 2; j++) {
        float c0 = node_tex_grad4(node_tex_hash4(I.x, I.y + uint(j), I.z + uint(k), I.w + uint(l)),
                                  f.x, f.y - float(j), f.z - float(k), f.w - float(l));
        float c1 = node_tex_grad4(node_tex_hash4(I.x + 1u, I.y + uint(j), I.z + uint(k), I.w + uint(l)),
                                  f.x - 1.0, f.y - float(j), f.z - float(k), f.w - float(l));
        y_mix[j] = node_tex_lerp(c0, c1, fade.x);
      }
      z_mix[k] = node_tex_lerp(y_mix[0], y_mix[1], fade.y);
    }
    w_mix[l] = node_tex_lerp(z_mix[0], z_mix[1], fade.z);
  }
  return node_tex_lerp(w_mix[0], w_mix[1], fade.w);
}

/* signed noise in about [−1, 1]: coordinates repeat every 100000 (C fmod), shifted by half a
 * lattice cell where |p| ≥ 10⁶ (float32 has no fraction left there, and Perlin noise is 0 on
 * the lattice: Blender's "precision correction"), then the OSL range factors noise_scale1..4 */
float node_tex_snoise(vec4 p, int dim)
{
  vec4 correction = 0.5 * vec4(greaterThanEqual(abs(p), vec4(1000000.0)));
  p = vec4(node_tex_fmod(p.x, 100000.0), node_tex_fmod(p.y, 100000.0), node_tex_fmod(p.z, 100000.0),
           node_tex_fmod(p.w, 100000.0)) + correction;
  if (dim == 1) {
    return 0.2500 * node_tex_perlin1(p.x);
  }
  if (dim == 2) {
    return 0.6616 * node_tex_perlin2(p.xy);
  }
  if (dim == 3) {
    return 0.9820 * node_tex_perlin3(p.xyz);
  }
  return 0.8344 * node_tex_perlin4(p);
}

/* ---- fractals (svm/fractal_noise.h) -------------------------------------------------------- */

/* Noise Texture types, as procedural.NOISE_TYPES numbers them */
#define NODE_TEX_MULTIFRACTAL 0
#define NODE_TEX_FBM 1
#define NODE_TEX_HYBRID_MULTIFRACTAL 2
#define NODE_TEX_RIDGED_MULTIFRACTAL 3
#define NODE_TEX_HETERO_TERRAIN 4

/* The five fractals of fractal_noise.h (fBM, Multifractal, Hetero Terrain, Hybrid and Ridged
 * Multifractal) as one loop over the octaves, the fractional remainder of Detail being the last
 * iteration (i > n). Each octave's signed noise is sampled at one call site: GLSL inlines every
 * call, and one site instead of a dozen keeps a material's shader small (compile time on
 * llvmpipe). The per-type accumulations keep Cycles' order of operations. */
float node_tex_fractal(vec4 p, int dim, int type, float detail, float roughness, float lacunarity,
                       float offset, float gain, bool normalize)
{
  int n = int(detail);
  float rmd = detail - floor(detail);
  int last = (rmd != 0.0 && type != NODE_TEX_RIDGED_MULTIFRACTAL) ? n + 1 : n;
  float fscale = 1.0, amp = 1.0, maxamp = 0.0, sum = 0.0, sum2 = 0.0;  /* fBM */
  float value = type == NODE_TEX_MULTIFRACTAL ? 1.0 : 0.0;
  float pwr = (type == NODE_TEX_HETERO_TERRAIN || type == NODE_TEX_RIDGED_MULTIFRACTAL) ? roughness : 1.0;
  float weight = 1.0, signal = 0.0;
  for (int i = 0; i <= last; i++) {
    if (type == NODE_TEX_HYBRID_MULTIFRACTAL && !(weight > 0.001)) {
      break;
    }
    float t = node_tex_snoise(type == NODE_TEX_FBM ? fscale * p : p, dim);
    bool rem = i > n;
    if (type == NODE_TEX_FBM) {
      if (rem) {
        sum2 = sum + t * amp;
      }
      else {
        sum += t * amp;
        maxamp += amp;
        amp *= roughness;
        fscale *= lacunarity;
      }
    }
    else if (type == NODE_TEX_MULTIFRACTAL) {
      value *= rem ? rmd * pwr * t + 1.0 : pwr * t + 1.0;
      pwr *= roughness;
    }
    else if (type == NODE_TEX_HETERO_TERRAIN) {
      if (i == 0) {
        value = offset + t;
      }
      else {
        float increment = (t + offset) * pwr * value;
        value += rem ? rmd * increment : increment;
        pwr *= roughness;
      }
    }
    else if (type == NODE_TEX_HYBRID_MULTIFRACTAL) {
      weight = min(weight, 1.0);
      float s = (t + offset) * pwr;
      if (rem) {
        value += rmd * weight * s;
      }
      else {
        pwr *= roughness;
        value += weight * s;
        weight *= gain * s;
      }
    }
    else { /* ridged */
      if (i == 0) {
        signal = offset - abs(t);
        signal *= signal;
        value = signal;
      }
      else {
        weight = clamp(signal * gain, 0.0, 1.0);
        signal = offset - abs(t);
        signal *= signal;
        signal *= weight;
        value += signal * pwr;
        pwr *= roughness;
      }
    }
    p *= type == NODE_TEX_FBM ? 1.0 : lacunarity;
  }
  if (type != NODE_TEX_FBM) {
    return value;
  }
  if (rmd != 0.0) {
    return normalize ? node_tex_lerp(0.5 * sum / maxamp + 0.5, 0.5 * sum2 / (maxamp + amp) + 0.5, rmd) :
                       node_tex_lerp(sum, sum2, rmd);
  }
  return normalize ? 0.5 * sum / maxamp + 0.5 : sum;
}

float node_tex_fbm(vec4 p, int dim, float detail, float roughness, float lacunarity, bool normalize)
{
  return node_tex_fractal(p, dim, NODE_TEX_FBM, detail, roughness, lacunarity, 0.0, 0.0, normalize);
}

/* the seeds' offsets in [100, 200] (noisetex.h random_float{,2,3,4}_offset). `precise`: a
 * fused multiply-add would move the offset by an ulp, and the highest octaves multiply it by up
 * to 2¹⁵ (the colour channels of a Detail 15 noise would differ from Cycles') */
vec4 node_tex_noise_offset(float seed, int dim)
{
  NODE_TEX_PRECISE vec4 o = vec4(0.0);
  if (dim == 1) {
    o.x = 100.0 + node_tex_hashf1(seed) * 100.0;
    return o;
  }
  for (int i = 0; i < dim; i++) {
    o[i] = 100.0 + node_tex_hashf2(seed, float(i)) * 100.0;
  }
  return o;
}

/* Noise Texture (svm/noisetex.h): p = vector·scale (xy for 2D, xyz and w·scale for 4D, w·scale in
 * x for 1D). Returns the Color; its x is the Fac. The distortion takes seeds 0..dim−1, the
 * colour's green and blue channels the next two. */
vec3 node_tex_noise(vec4 p, int dim, int type, float detail, float roughness, float lacunarity,
                    float offset, float gain, float distortion, bool normalize, bool want_color)
{
  detail = clamp(detail, 0.0, 15.0);
  roughness = max(roughness, 0.0);
  if (distortion != 0.0) {
    vec4 d = vec4(0.0);
    for (int i = 0; i < dim; i++) {
      d[i] = node_tex_snoise(p + node_tex_noise_offset(float(i), dim), dim) * distortion;
    }
    p += d;
  }
  vec3 color = vec3(0.0);
  for (int c = 0; c < (want_color ? 3 : 1); c++) {
    vec4 q = c == 0 ? p : p + node_tex_noise_offset(float(dim + c - 1), dim);
    color[c] = node_tex_fractal(q, dim, type, detail, roughness, lacunarity, offset, gain, normalize);
  }
  return want_color ? color : vec3(color.x);
}

/* ---- Voronoi (svm/voronoi.h) ---------------------------------------------------------------- */

#define NODE_TEX_VORONOI_F1 0
#define NODE_TEX_VORONOI_F2 1
#define NODE_TEX_VORONOI_SMOOTH_F1 2
#define NODE_TEX_VORONOI_EDGE 3
#define NODE_TEX_VORONOI_RADIUS 4

#define NODE_TEX_EUCLIDEAN 0
#define NODE_TEX_MANHATTAN 1
#define NODE_TEX_CHEBYCHEV 2
#define NODE_TEX_MINKOWSKI 3

float node_tex_voronoi_distance(vec4 a, vec4 b, int dim, int metric, float exponent)
{
  vec4 d = abs(a - b);
  if (dim == 1) {
    return d.x;
  }
  if (metric == NODE_TEX_EUCLIDEAN) {
    return dim == 2 ? length(d.xy) : dim == 3 ? length(d.xyz) : length(d);
  }
  if (metric == NODE_TEX_MANHATTAN) {
    return dim == 2 ? d.x + d.y : dim == 3 ? d.x + d.y + d.z : d.x + d.y + d.z + d.w;
  }
  if (metric == NODE_TEX_CHEBYCHEV) {
    return dim == 2 ? max(d.x, d.y) : dim == 3 ? max(max(d.x, d.y), d.z) : max(max(d.x, d.y), max(d.z, d.w));
  }
  float s = pow(d.x, exponent) + pow(d.y, exponent);
  if (dim > 2) {
    s += pow(d.z, exponent);
  }
  if (dim > 3) {
    s += pow(d.w, exponent);
  }
  return pow(s, 1.0 / exponent);
}

/* the search window: offsets −r..r along the first dim axes, 0 along the others */
ivec4 node_tex_window(int dim, int r)
{
  return ivec4(r, dim > 1 ? r : 0, dim > 2 ? r : 0, dim > 3 ? r : 0);
}

/* Cycles' smoothstep(0, 1, x) */
float node_tex_smoothstep01(float x)
{
  if (x < 0.0) {
    return 0.0;
  }
  if (x >= 1.0) {
    return 1.0;
  }
  return (3.0 - 2.0 * x) * (x * x);
}

/* one octave of F1 / F2 / Smooth F1: distance, colour and (absolute) position of the feature.
 * The feature points are `precise` (no fused multiply-add on a GPU): their Position output is
 * bit-exact with Cycles', which matters to a White Noise that hashes it. */
void node_tex_voronoi_octave(vec4 coord, int dim, int feature, int metric, float exponent, float randomness,
                             float smoothness, out float dist, out vec3 color, out vec4 pos)
{
  vec4 cell = floor(coord);
  vec4 local = coord - cell;
  ivec4 icell = ivec4(cell);
  if (feature == NODE_TEX_VORONOI_SMOOTH_F1) {
    ivec4 r = node_tex_window(dim, 2);
    /* Blender 5: the first cell gets h = 1 (voronoi.h, smoothDistance starts at 0) */
    float sd = 0.0, h = -1.0;
    vec3 sc = vec3(0.0);
    vec4 sp = vec4(0.0);
    for (int u = -r.w; u <= r.w; u++) {
      for (int k = -r.z; k <= r.z; k++) {
        for (int j = -r.y; j <= r.y; j++) {
          for (int i = -r.x; i <= r.x; i++) {
            ivec4 ioff = ivec4(i, j, k, u);
            vec4 off = vec4(ioff);
            NODE_TEX_PRECISE vec4 pp = off + node_tex_cell_point(cell.x + off.x, icell + ioff, dim) * randomness;
            float d = node_tex_voronoi_distance(pp, local, dim, metric, exponent);
            h = h == -1.0 ? 1.0 : node_tex_smoothstep01(0.5 + 0.5 * (sd - d) / smoothness);
            float corr = smoothness * h * (1.0 - h);
            sd = node_tex_lerp(sd, d, h) - corr;
            corr /= 1.0 + 3.0 * smoothness;
            sc = node_tex_lerp3(sc, node_tex_cell_color(cell.x + off.x, icell + ioff, dim), h) - corr;
            sp = node_tex_lerp4(sp, pp, h) - corr;
          }
        }
      }
    }
    dist = sd;
    color = sc;
    pos = cell + sp;
    return;
  }
  ivec4 r = node_tex_window(dim, 1);
  const float flt_max = 3.402823466e38;
  float d1 = flt_max, d2 = flt_max;
  vec4 o1 = vec4(0.0), o2 = vec4(0.0), p1 = vec4(0.0), p2 = vec4(0.0);
  for (int u = -r.w; u <= r.w; u++) {
    for (int k = -r.z; k <= r.z; k++) {
      for (int j = -r.y; j <= r.y; j++) {
        for (int i = -r.x; i <= r.x; i++) {
          ivec4 ioff = ivec4(i, j, k, u);
            vec4 off = vec4(ioff);
          NODE_TEX_PRECISE vec4 pp = off + node_tex_cell_point(cell.x + off.x, icell + ioff, dim) * randomness;
          float d = node_tex_voronoi_distance(pp, local, dim, metric, exponent);
          if (d < d1) {
            d2 = d1; o2 = o1; p2 = p1;
            d1 = d; o1 = off; p1 = pp;
          }
          else if (d < d2) {
            d2 = d; o2 = off; p2 = pp;
          }
        }
      }
    }
  }
  if (feature == NODE_TEX_VORONOI_F2) {
    dist = d2;
    color = node_tex_cell_color(cell.x + o2.x, icell + ivec4(o2), dim);
    pos = p2 + cell;
  }
  else {
    dist = d1;
    color = node_tex_cell_color(cell.x + o1.x, icell + ivec4(o1), dim);
    pos = p1 + cell;
  }
}

/* distance to the nearest cell edge, one octave (Euclidean; 1D: to the midpoints) */
float node_tex_voronoi_edge_octave(vec4 coord, int dim, float randomness)
{
  vec4 cell = floor(coord);
  vec4 local = coord - cell;
  ivec4 icell = ivec4(cell);
  if (dim == 1) {
    float mid = node_tex_hashf1(cell.x) * randomness;
    float left = -1.0 + node_tex_hashf1(cell.x - 1.0) * randomness;
    float right = 1.0 + node_tex_hashf1(cell.x + 1.0) * randomness;
    return min(abs((mid + left) / 2.0 - local.x), abs((mid + right) / 2.0 - local.x));
  }
  ivec4 r = node_tex_window(dim, 1);
  vec4 closest = vec4(0.0);
  float md = 3.402823466e38;
  for (int u = -r.w; u <= r.w; u++) {
    for (int k = -r.z; k <= r.z; k++) {
      for (int j = -r.y; j <= r.y; j++) {
        for (int i = -r.x; i <= r.x; i++) {
          ivec4 ioff = ivec4(i, j, k, u);
            vec4 off = vec4(ioff);
          vec4 v = off + node_tex_cell_point(cell.x + off.x, icell + ioff, dim) * randomness - local;
          float d = dot(v, v);
          if (d < md) {
            md = d;
            closest = v;
          }
        }
      }
    }
  }
  md = 3.402823466e38;
  for (int u = -r.w; u <= r.w; u++) {
    for (int k = -r.z; k <= r.z; k++) {
      for (int j = -r.y; j <= r.y; j++) {
        for (int i = -r.x; i <= r.x; i++) {
          ivec4 ioff = ivec4(i, j, k, u);
            vec4 off = vec4(ioff);
          vec4 v = off + node_tex_cell_point(cell.x + off.x, icell + ioff, dim) * randomness - local;
          vec4 perp = v - closest;
          if (dot(perp, perp) > 0.0001) {
            md = min(md, dot((closest + v) / 2.0, normalize(perp)));
          }
        }
      }
    }
  }
  return md;
}

/* N-Sphere Radius: half the distance from the nearest feature point to its nearest neighbour */
float node_tex_voronoi_radius(vec4 coord, int dim, float randomness)
{
  vec4 cell = floor(coord);
  vec4 local = coord - cell;
  ivec4 icell = ivec4(cell);
  ivec4 r = node_tex_window(dim, 1);
  vec4 closest = vec4(0.0), closest_off = vec4(0.0);
  float md = 3.402823466e38;
  for (int u = -r.w; u <= r.w; u++) {
    for (int k = -r.z; k <= r.z; k++) {
      for (int j = -r.y; j <= r.y; j++) {
        for (int i = -r.x; i <= r.x; i++) {
          ivec4 ioff = ivec4(i, j, k, u);
            vec4 off = vec4(ioff);
          NODE_TEX_PRECISE vec4 pp = off + node_tex_cell_point(cell.x + off.x, icell + ioff, dim) * randomness;
          float d = dim == 1 ? abs(pp.x - local.x) : distance(pp, local);
          if (d < md) {
            md = d;
            closest = pp;
            closest_off = off;
          }
        }
      }
    }
  }
  md = 3.402823466e38;
  vec4 second = vec4(0.0);
  for (int u = -r.w; u <= r.w; u++) {
    for (int k = -r.z; k <= r.z; k++) {
      for (int j = -r.y; j <= r.y; j++) {
        for (int i = -r.x; i <= r.x; i++) {
          if (i == 0 && j == 0 && k == 0 && u == 0) {
            continue;
          }
          ivec4 ioff = ivec4(i, j, k, u) + ivec4(closest_off);
          vec4 off = vec4(ioff);
          NODE_TEX_PRECISE vec4 pp = off + node_tex_cell_point(cell.x + off.x, icell + ioff, dim) * randomness;
          float d = distance(closest, pp);
          if (d < md) {
            md = d;
            second = pp;
          }
        }
      }
    }
  }
  return distance(second, closest) / 2.0;
}

/* Voronoi Texture: coord = vector·scale (and w·scale), as the node's dimensions lay it out.
 * Outputs the Distance (or Radius), Color and Position (xyz; w in .w). */
void node_tex_voronoi(vec4 coord, int dim, int feature, int metric, float scale, float detail,
                      float roughness, float lacunarity, float smoothness, float exponent,
                      float randomness, bool normalize, out float dist, out vec3 color, out vec4 pos)
{
  detail = clamp(detail, 0.0, 15.0);
  roughness = clamp(roughness, 0.0, 1.0);
  randomness = clamp(randomness, 0.0, 1.0);
  smoothness = clamp(smoothness / 2.0, 0.0, 0.5);
  dist = 0.0;
  color = vec3(0.0);
  pos = vec4(0.0);
  bool zero_input = detail == 0.0 || roughness == 0.0 || lacunarity == 0.0;
  float octave_scale = 1.0, amplitude = 1.0;
  if (feature == NODE_TEX_VORONOI_RADIUS) {
    dist = node_tex_voronoi_radius(coord, dim, randomness);
    return;
  }
  if (feature == NODE_TEX_VORONOI_EDGE) {
    float half_r = 0.5 + 0.5 * randomness;
    float max_amplitude = half_r;
    float d = 8.0;
    for (int i = 0; float(i) <= ceil(detail); ++i) {
      float od = node_tex_voronoi_edge_octave(coord * octave_scale, dim, randomness);
      if (zero_input) {
        d = od;
        break;
      }
      if (float(i) <= detail) {
        max_amplitude = node_tex_lerp(max_amplitude, half_r / octave_scale, amplitude);
        d = node_tex_lerp(d, min(d, od / octave_scale), amplitude);
        octave_scale *= lacunarity;
        amplitude *= roughness;
      }
      else {
        float rmd = detail - floor(detail);
        if (rmd != 0.0) {
          float la = node_tex_lerp(max_amplitude, half_r / octave_scale, amplitude);
          max_amplitude = node_tex_lerp(max_amplitude, la, rmd);
          float ld = node_tex_lerp(d, min(d, od / octave_scale), amplitude);
          d = node_tex_lerp(d, min(d, ld), rmd);
        }
      }
    }
    dist = normalize ? d / max_amplitude : d;
    return;
  }
  float hr = 0.5 + 0.5 * randomness;
  float max_distance = dim == 1 ? hr : node_tex_voronoi_distance(vec4(0.0), vec4(hr), dim, metric, exponent);
  if (feature == NODE_TEX_VORONOI_F2) {
    max_distance *= 2.0;
  }
  float max_amplitude = 0.0;
  for (int i = 0; float(i) <= ceil(detail); ++i) {
    float od;
    vec3 oc;
    vec4 op;
    node_tex_voronoi_octave(coord * octave_scale, dim, feature, metric, exponent, randomness, smoothness,
                            od, oc, op);
    if (zero_input) {
      max_amplitude = 1.0;
      dist = od;
      color = oc;
      pos = op;
      break;
    }
    if (float(i) <= detail) {
      max_amplitude += amplitude;
      dist += od * amplitude;
      color += oc * amplitude;
      pos = node_tex_lerp4(pos, op * (1.0 / octave_scale), amplitude);
      octave_scale *= lacunarity;
      amplitude *= roughness;
    }
    else {
      float rmd = detail - floor(detail);
      if (rmd != 0.0) {
        max_amplitude = node_tex_lerp(max_amplitude, max_amplitude + amplitude, rmd);
        dist = node_tex_lerp(dist, dist + od * amplitude, rmd);
        color = node_tex_lerp3(color, color + oc * amplitude, rmd);
        pos = node_tex_lerp4(pos, node_tex_lerp4(pos, op * (1.0 / octave_scale), amplitude), rmd);
      }
    }
  }
  if (normalize) {
    dist /= max_amplitude * max_distance;
    color /= max_amplitude;
  }
  pos = scale != 0.0 ? pos * (1.0 / scale) : vec4(0.0);
}

/* ---- White Noise (svm/white_noise.h) --------------------------------------------------------- */

/* the float hashes of the point itself: x = hash_float{,2,3,4}_to_float (the Value),
 * (x, y, z) = hash_float{,2,3,4}_to_float3 (the Color; its first channel is the Value) */
vec3 node_tex_white_noise(vec4 k, int dim)
{
  if (dim == 1) {
    return vec3(node_tex_hashf1(k.x), node_tex_hashf2(k.x, 1.0), node_tex_hashf2(k.x, 2.0));
  }
  if (dim == 2) {
    return vec3(node_tex_hashf2(k.x, k.y), node_tex_hashf3(k.x, k.y, 1.0), node_tex_hashf3(k.x, k.y, 2.0));
  }
  if (dim == 3) {
    return vec3(node_tex_hashf3(k.x, k.y, k.z), node_tex_hashf4(vec4(k.xyz, 1.0)), node_tex_hashf4(vec4(k.xyz, 2.0)));
  }
  return vec3(node_tex_hashf4(k), node_tex_hashf4(k.zxwy), node_tex_hashf4(k.wzyx));
}

/* ---- Wave (svm/wave.h) ---------------------------------------------------------------------- */

/* type 0 bands / 1 rings; direction: bands X, Y, Z, diagonal = 0..3, rings X, Y, Z, spherical =
 * 0..3; profile sine / saw / triangle = 0..2 */
float node_tex_wave(vec3 p, int type, int direction, int profile, float distortion, float detail,
                    float dscale, float droughness, float phase)
{
  p = (p + 0.000001) * 0.999999;
  float n;
  if (type == 0) {
    n = direction == 0 ? p.x * 20.0 : direction == 1 ? p.y * 20.0 : direction == 2 ? p.z * 20.0 :
                                                                        (p.x + p.y + p.z) * 10.0;
  }
  else {
    vec3 rp = p;
    if (direction == 0) {
      rp *= vec3(0.0, 1.0, 1.0);
    }
    else if (direction == 1) {
      rp *= vec3(1.0, 0.0, 1.0);
    }
    else if (direction == 2) {
      rp *= vec3(1.0, 1.0, 0.0);
    }
    n = length(rp) * 20.0;
  }
  n += phase;
  if (distortion != 0.0) {
    n += distortion * (node_tex_fbm(vec4(p * dscale, 0.0), 3, detail, droughness, 2.0, true) * 2.0 - 1.0);
  }
  if (profile == 0) {
    return 0.5 + 0.5 * sin(n - 1.5707963267948966);
  }
  n /= 6.2831853071795865;
  if (profile == 1) {
    return n - floor(n);
  }
  return abs(n - floor(n + 0.5)) * 2.0;
}

/* ---- Checker (svm/checker.h) ---------------------------------------------------------------- */

float node_tex_checker(vec3 p)
{
  p = (p + 0.000001) * 0.999999;
  ivec3 i = abs(ivec3(floor(p)));
  return ((i.x % 2 == i.y % 2) == (i.z % 2 == 1)) ? 1.0 : 0.0;
}

/* ---- Brick (svm/brick.h) -------------------------------------------------------------------- */

float node_tex_brick_noise(uint n)
{
  n = (n + 1013u) & 0x7fffffffu;
  n = (n >> 13) ^ n;
  uint nn = (n * (n * n * 60493u + 19990303u) + 1376312589u) & 0x7fffffffu;
  return 0.5 * (float(nn) / 1073741824.0);
}

/* (tint, mortar) */
vec2 node_tex_brick(vec3 p, float mortar_size, float mortar_smooth, float bias, float brick_width,
                    float row_height, float offset_amount, int offset_frequency, float squash_amount,
                    int squash_frequency)
{
  int rownum = int(floor(p.y / row_height));
  float offset = 0.0;
  if (offset_frequency != 0 && squash_frequency != 0) {
    /* C's remainder of a negative row is negative: only whether it is 0 matters */
    brick_width *= (abs(rownum) % squash_frequency) != 0 ? 1.0 : squash_amount;
    offset = (abs(rownum) % offset_frequency) != 0 ? 0.0 : brick_width * offset_amount;
  }
  int bricknum = int(floor((p.x + offset) / brick_width));
  float x = (p.x + offset) - brick_width * float(bricknum);
  float y = p.y - row_height * float(rownum);
  float tint = clamp(node_tex_brick_noise(uint((rownum << 16) + (bricknum & 0xFFFF))) + bias, 0.0, 1.0);
  float min_dist = min(min(x, y), min(brick_width - x, row_height - y));
  float mortar;
  if (min_dist >= mortar_size) {
    mortar = 0.0;
  }
  else if (mortar_smooth == 0.0) {
    mortar = 1.0;
  }
  else {
    float t = clamp((1.0 - min_dist / mortar_size) / mortar_smooth, 0.0, 1.0);
    mortar = (3.0 - 2.0 * t) * t * t;
  }
  return vec2(tint, mortar);
}

/* ---- Gradient (svm/gradient.h) -------------------------------------------------------------- */

/* type: linear, quadratic, easing, diagonal, spherical, quadratic sphere, radial = 0..6 */
float node_tex_gradient(vec3 p, int type)
{
  float f = 0.0;
  if (type == 0) {
    f = p.x;
  }
  else if (type == 1) {
    float r = max(p.x, 0.0);
    f = r * r;
  }
  else if (type == 2) {
    float r = clamp(p.x, 0.0, 1.0);
    float t = r * r;
    f = 3.0 * t - 2.0 * t * r;
  }
  else if (type == 3) {
    f = (p.x + p.y) * 0.5;
  }
  else if (type == 6) {
    f = (p.x == 0.0 && p.y == 0.0 ? 0.0 : atan(p.y, p.x)) / 6.2831853071795865 + 0.5;
  }
  else {
    float r = max(0.999999 - sqrt(p.x * p.x + p.y * p.y + p.z * p.z), 0.0);
    f = type == 5 ? r * r : r;
  }
  return clamp(f, 0.0, 1.0);
}

/* ---- Magic (svm/magic.h) -------------------------------------------------------------------- */

vec3 node_tex_magic(vec3 p, float scale, int depth, float distortion)
{
  const float two_pi = 6.2831853071795865;
  float px = node_tex_fmod(p.x, two_pi), py = node_tex_fmod(p.y, two_pi), pz = node_tex_fmod(p.z, two_pi);
  float x = sin((px + py + pz) * 5.0 * scale);
  float y = cos((-px + py - pz) * 5.0 * scale);
  float z = -cos((-px - py + pz) * 5.0 * scale);
  if (depth > 0) {
    x *= distortion;
    y *= distortion;
    z *= distortion;
    y = -cos(x - y + z);
    y *= distortion;
    if (depth > 1) {
      x = cos(x - y - z);
      x *= distortion;
      if (depth > 2) {
        z = sin(-x - y - z);
        z *= distortion;
        if (depth > 3) {
          x = -cos(-x + y - z);
          x *= distortion;
          if (depth > 4) {
            y = -sin(-x + y + z);
            y *= distortion;
            if (depth > 5) {
              y = -cos(-x + y + z);
              y *= distortion;
              if (depth > 6) {
                x = cos(x + y + z);
                x *= distortion;
                if (depth > 7) {
                  z = sin(x + y - z);
                  z *= distortion;
                  if (depth > 8) {
                    x = -cos(-x - y + z);
                    x *= distortion;
                    if (depth > 9) {
                      y = -sin(x - y + z);
                      y *= distortion;
                    }
                  }
                }
              }
            }
          }
        }
      }
    }
  }
  if (distortion != 0.0) {
    distortion *= 2.0;
    x /= distortion;
    y /= distortion;
    z /= distortion;
  }
  return vec3(0.5 - x, 0.5 - y, 0.5 - z);
}
