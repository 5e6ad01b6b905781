/* Converter and colour nodes (scene/nodes/converter.py, scene/nodes/color.py): Math, Vector
 * Math, Mix / MixRGB blend modes, HSV/HSL conversions, Hue/Saturation/Value, Bright/Contrast,
 * Gamma, Invert, Map Range, Clamp, Blackbody, Mapping and Vector Rotate.
 *
 * The behaviour matched is Cycles' (the render we compare with):
 * intern/cycles/kernel/svm/{math_util,math,mix,color_util,hsv,brightness,gamma,invert,clamp,
 * map_range,mapping_util,vector_rotate,blackbody}.h and intern/cycles/util/{math_float,color,
 * transform}.h. The code is ours. Where GLSL differs from C (fmod, atan2(0, 0), clamp with
 * min > max, pow of a negative base) the C behaviour is written out explicitly.
 *
 * Colour ramps and curves are not here: the compiler bakes them into per-node constant tables
 * (Cycles does the same: 257-entry tables, see color.py). */

/* ---- scalar math (util/math_base.h semantics) ---------------------------------------------- */

/* C fmodf: the remainder with the sign of a (truncated division); 0 for b = 0 (safe_modulo) */
float node_math_fmod(float a, float b)
{
  if (b == 0.0) {
    return 0.0;
  }
  float r = a - b * trunc(a / b);
  /* a/b rounded up across an integer: keep |r| < |b| with the sign of a, as fmodf does */
  if (abs(r) >= abs(b)) {
    r -= b * trunc(r / b);
  }
  if (r != 0.0 && sign(r) != sign(a)) {
    r += abs(b) * sign(a);
  }
  return r;
}

/* a − floor(a/b)·b (safe_floored_modulo) */
float node_math_floored_mod(float a, float b)
{
  return b != 0.0 ? a - floor(a / b) * b : 0.0;
}

/* C powf with Cycles' safe_powf guards: a negative base needs an integer exponent, else 0 */
float node_math_pow(float a, float b)
{
  if (b == 0.0) {
    return 1.0;
  }
  if (a < 0.0) {
    if (b != trunc(b)) {
      return 0.0;
    }
    float p = pow(-a, b);
    return mod(b, 2.0) == 0.0 ? p : -p;
  }
  if (a == 0.0) {
    return b > 0.0 ? 0.0 : 1e30;     /* powf(0, negative) = inf */
  }
  return pow(a, b);
}

/* log base b of a (safe_logf) */
float node_math_log(float a, float b)
{
  if (a <= 0.0 || b <= 0.0) {
    return 0.0;
  }
  return node_safe_divide(log(a), log(b));
}

float node_math_inversesqrt(float a)
{
  return a > 0.0 ? 1.0 / sqrt(a) : 0.0;
}

/* wrapf(value, max, min) */
float node_math_wrap(float v, float hi, float lo)
{
  float range = hi - lo;
  return range != 0.0 ? v - range * floor((v - lo) / range) : lo;
}

float node_math_pingpong(float a, float b)
{
  if (b == 0.0) {
    return 0.0;
  }
  float f = (a - b) / (b * 2.0);
  return abs((f - floor(f)) * b * 2.0 - b);
}

/* polynomial smooth minimum (smoothminf) */
float node_math_smoothmin(float a, float b, float k)
{
  if (k != 0.0) {
    float h = max(k - abs(a - b), 0.0) / k;
    return min(a, b) - h * h * h * k * (1.0 / 6.0);
  }
  return min(a, b);
}

float node_math_compare(float a, float b, float eps)
{
  return (a == b || abs(a - b) <= max(eps, 1.1920929e-07)) ? 1.0 : 0.0;
}

/* C atan2f: defined at the origin (0) */
float node_math_atan2(float y, float x)
{
  if (x == 0.0 && y == 0.0) {
    return 0.0;
  }
  return atan(y, x);
}

/* asin / acos of the input clamped to [-1, 1] (safe_asinf), through atan: GLSL's asin and acos
 * are approximations (llvmpipe's were 4e-4 off) where atan keeps float precision */
float node_math_asin(float a)
{
  a = clamp(a, -1.0, 1.0);
  return atan(a, sqrt((1.0 - a) * (1.0 + a)));
}

float node_math_acos(float a)
{
  a = clamp(a, -1.0, 1.0);
  return atan(sqrt((1.0 - a) * (1.0 + a)), a);
}

/* tanh without exp overflow for large |x| */
float node_math_tanh(float x)
{
  return tanh(clamp(x, -20.0, 20.0));
}

/* ---- vector math (util/math_float3.h) ------------------------------------------------------- */

vec3 node_math_safe_divide3(vec3 a, vec3 b)
{
  return vec3(node_safe_divide(a.x, b.x), node_safe_divide(a.y, b.y), node_safe_divide(a.z, b.z));
}

vec3 node_math_project(vec3 v, vec3 onto)
{
  float l2 = dot(onto, onto);
  return l2 != 0.0 ? (dot(v, onto) / l2) * onto : vec3(0.0);
}

vec3 node_math_reflect(vec3 i, vec3 n)
{
  vec3 u = node_safe_normalize(n);
  return i - 2.0 * u * dot(i, u);
}

vec3 node_math_refract(vec3 i, vec3 n, float eta)
{
  vec3 u = node_safe_normalize(n);
  float d = dot(u, i);
  float k = 1.0 - eta * eta * (1.0 - d * d);
  return k < 0.0 ? vec3(0.0) : eta * i - (eta * d + sqrt(k)) * u;
}

vec3 node_math_pow3(vec3 a, vec3 b)
{
  return vec3(node_math_pow(a.x, b.x), node_math_pow(a.y, b.y), node_math_pow(a.z, b.z));
}

vec3 node_math_fmod3(vec3 a, vec3 b)
{
  return vec3(node_math_fmod(a.x, b.x), node_math_fmod(a.y, b.y), node_math_fmod(a.z, b.z));
}

vec3 node_math_wrap3(vec3 v, vec3 hi, vec3 lo)
{
  return vec3(node_math_wrap(v.x, hi.x, lo.x), node_math_wrap(v.y, hi.y, lo.y), node_math_wrap(v.z, hi.z, lo.z));
}

/* ---- clamp and map range (clamp.h, map_range.h) --------------------------------------------- */

/* C clamp: min(max(v, lo), hi) — GLSL clamp is undefined for lo > hi */
float node_math_clamp(float v, float lo, float hi)
{
  return min(max(v, lo), hi);
}

/* Clamp › Range (and Map Range's clamp): the bounds in either order */
float node_math_clamp_range(float v, float a, float b)
{
  return a > b ? node_math_clamp(v, b, a) : node_math_clamp(v, a, b);
}

vec3 node_math_clamp_range3(vec3 v, vec3 a, vec3 b)
{
  return vec3(node_math_clamp_range(v.x, a.x, b.x), node_math_clamp_range(v.y, a.y, b.y),
              node_math_clamp_range(v.z, a.z, b.z));
}

/* util smoothstep: 0 below e0, 1 from e1 on, the cubic between */
float node_math_smoothstep(float e0, float e1, float x)
{
  if (x < e0) {
    return 0.0;
  }
  if (x >= e1) {
    return 1.0;
  }
  float t = (x - e0) / (e1 - e0);
  return (3.0 - 2.0 * t) * t * t;
}

float node_math_smootherstep(float e0, float e1, float x)
{
  float t = clamp(node_safe_divide(x - e0, e1 - e0), 0.0, 1.0);
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

/* Map Range (float): mode 0 linear, 1 stepped, 2 smoothstep, 3 smootherstep; 0 when the
 * source range is empty (svm_node_map_range) */
float node_math_map_range(float v, float fmin, float fmax, float tmin, float tmax, float steps, int mode)
{
  if (fmax == fmin) {
    return 0.0;
  }
  float f;
  if (mode == 0) {
    f = (v - fmin) / (fmax - fmin);
  }
  else if (mode == 1) {
    f = (v - fmin) / (fmax - fmin);
    f = steps > 0.0 ? floor(f * (steps + 1.0)) / steps : 0.0;
  }
  else if (mode == 2) {
    f = fmin > fmax ? 1.0 - node_math_smoothstep(fmax, fmin, v) : node_math_smoothstep(fmin, fmax, v);
  }
  else {
    f = fmin > fmax ? 1.0 - node_math_smootherstep(fmax, fmin, v) : node_math_smootherstep(fmin, fmax, v);
  }
  return tmin + f * (tmax - tmin);
}

/* Map Range (vector, svm_node_vector_map_range): per component, a degenerate source range gives
 * factor 0 (safe_divide) */
vec3 node_math_map_range3(vec3 v, vec3 fmin, vec3 fmax, vec3 tmin, vec3 tmax, vec3 steps, int mode)
{
  vec3 f = node_math_safe_divide3(v - fmin, fmax - fmin);
  if (mode == 1) {
    f = vec3(steps.x > 0.0 ? floor(f.x * (steps.x + 1.0)) / steps.x : 0.0,
             steps.y > 0.0 ? floor(f.y * (steps.y + 1.0)) / steps.y : 0.0,
             steps.z > 0.0 ? floor(f.z * (steps.z + 1.0)) / steps.z : 0.0);
  }
  else if (mode == 2) {
    f = clamp(f, 0.0, 1.0);
    f = (3.0 - 2.0 * f) * f * f;
  }
  else if (mode == 3) {
    f = clamp(f, 0.0, 1.0);
    f = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
  }
  return tmin + f * (tmax - tmin);
}

/* ---- rotations (util/transform.h euler_to_transform, rotate_around_axis) ---------------------- */

/* the matrix of an XYZ Euler rotation: Rz·Ry·Rx (x applied first) */
mat3 node_math_euler_xyz(vec3 e)
{
  float cx = cos(e.x), cy = cos(e.y), cz = cos(e.z);
  float sx = sin(e.x), sy = sin(e.y), sz = sin(e.z);
  /* columns */
  return mat3(vec3(cy * cz, cy * sz, -sy),
              vec3(sy * sx * cz - cx * sz, sy * sx * sz + cx * cz, cy * sx),
              vec3(sy * cx * cz + sx * sz, sy * cx * sz - sx * cz, cy * cx));
}

/* Rodrigues: p about a unit axis by angle */
vec3 node_math_rotate_axis(vec3 p, vec3 axis, float angle)
{
  float c = cos(angle), s = sin(angle);
  return p * c + cross(axis, p) * s + axis * (dot(axis, p) * (1.0 - c));
}

/* Mapping node (mapping_util.h svm_mapping): type 0 point, 1 texture, 2 vector, 3 normal */
vec3 node_math_mapping(vec3 v, vec3 loc, vec3 rot, vec3 scale, int type)
{
  mat3 r = node_math_euler_xyz(rot);
  if (type == 0) {
    return r * (v * scale) + loc;
  }
  if (type == 1) {
    return node_math_safe_divide3(transpose(r) * (v - loc), scale);
  }
  if (type == 2) {
    return r * (v * scale);
  }
  return node_safe_normalize(r * node_math_safe_divide3(v, scale));
}

/* ---- blackbody (math_util.h svm_math_blackbody_color_rec709, kernel/tables.h fit) ------------- */

vec3 node_color_blackbody(float t)
{
  if (t >= 12000.0) {
    return vec3(0.8262954810464208, 0.9945080501520986, 1.566307710274283);
  }
  if (t < 800.0) {
    return vec3(5.413294490189271, 0.0, 0.0);   /* G, B of the fit are negative: clamped */
  }
  /* the fit's coefficients: R, G = a/t + b·t + c; B = ((a·t + b)·t + c)·t + d, in seven ranges */
  vec3 r, g;
  vec4 b;
  if (t >= 6365.0) {
    r = vec3(3.78717450e+03, 9.35907826e-06, 3.99075871e-01);
    g = vec3(-5.00799571e+02, -4.59832026e-06, 1.09098763e+00);
    b = vec4(6.72650283e-13, -2.73078809e-08, 4.24098264e-04, -7.52335691e-01);
  }
  else if (t >= 3315.0) {
    r = vec3(4.59509185e+03, 2.87495649e-05, 1.50345020e-01);
    g = vec3(-1.17554822e+03, -2.16378048e-05, 1.30408023e+00);
    b = vec4(-1.61997957e-13, -1.64216008e-08, 3.86216271e-04, -7.38077418e-01);
  }
  else if (t >= 1902.0) {
    r = vec3(4.67028036e+03, 2.91258199e-05, 1.26703442e-01);
    g = vec3(-1.42529332e+03, -4.01150431e-05, 1.43972784e+00);
    b = vec4(-1.97075738e-11, 1.75359352e-07, -2.50542825e-04, -2.22783266e-02);
  }
  else if (t >= 1449.0) {
    r = vec3(4.09461742e+03, -1.27446582e-04, 7.25731635e-01);
    g = vec3(-1.26571316e+03, 4.87340896e-06, 1.27054498e+00);
    b = vec4(-3.61460868e-11, 2.84822009e-07, -4.93211319e-04, 1.56723440e-01);
  }
  else if (t >= 1167.0) {
    r = vec3(3.34143193e+03, -4.86551192e-04, 1.76486769e+00);
    g = vec3(-1.02363977e+03, 1.20223470e-04, 9.36662319e-01);
    b = vec4(-1.40949732e-11, 1.89878968e-07, -3.56632824e-04, 9.10767778e-02);
  }
  else if (t >= 965.0) {
    r = vec3(2.48845471e+03, -1.11330907e-03, 3.22621544e+00);
    g = vec3(-7.55994277e+02, 3.16730098e-04, 4.78306139e-01);
    b = vec4(2.40430366e-11, 5.55021075e-08, -1.98503712e-04, 2.89312858e-02);
  }
  else {
    r = vec3(1.61919106e+03, -2.05010916e-03, 5.02995757e+00);
    g = vec3(-4.88999748e+02, 6.04330754e-04, -7.55807526e-02);
    b = vec4(5.96945309e-11, -4.85742887e-08, -9.70622247e-05, -4.07936148e-03);
  }
  float inv = 1.0 / t;
  vec3 c = vec3(r.x * inv + r.y * t + r.z, g.x * inv + g.y * t + g.z, ((b.x * t + b.y) * t + b.z) * t + b.w);
  return max(c, vec3(0.0));
}

/* ---- wavelength (wavelength.h): the CIE 1931 2° colour matching functions at 5 nm from 380 nm
 * (kernel/tables.h cie_color_match), XYZ → Rec.709 (D65) scaled by 1 / 2.52, negatives clamped */
const vec3 node_color_cie[81] = vec3[81](
  vec3(0.0014, 0.0000, 0.0065), vec3(0.0022, 0.0001, 0.0105), vec3(0.0042, 0.0001, 0.0201),
  vec3(0.0076, 0.0002, 0.0362), vec3(0.0143, 0.0004, 0.0679), vec3(0.0232, 0.0006, 0.1102),
  vec3(0.0435, 0.0012, 0.2074), vec3(0.0776, 0.0022, 0.3713), vec3(0.1344, 0.0040, 0.6456),
  vec3(0.2148, 0.0073, 1.0391), vec3(0.2839, 0.0116, 1.3856), vec3(0.3285, 0.0168, 1.6230),
  vec3(0.3483, 0.0230, 1.7471), vec3(0.3481, 0.0298, 1.7826), vec3(0.3362, 0.0380, 1.7721),
  vec3(0.3187, 0.0480, 1.7441), vec3(0.2908, 0.0600, 1.6692), vec3(0.2511, 0.0739, 1.5281),
  vec3(0.1954, 0.0910, 1.2876), vec3(0.1421, 0.1126, 1.0419), vec3(0.0956, 0.1390, 0.8130),
  vec3(0.0580, 0.1693, 0.6162), vec3(0.0320, 0.2080, 0.4652), vec3(0.0147, 0.2586, 0.3533),
  vec3(0.0049, 0.3230, 0.2720), vec3(0.0024, 0.4073, 0.2123), vec3(0.0093, 0.5030, 0.1582),
  vec3(0.0291, 0.6082, 0.1117), vec3(0.0633, 0.7100, 0.0782), vec3(0.1096, 0.7932, 0.0573),
  vec3(0.1655, 0.8620, 0.0422), vec3(0.2257, 0.9149, 0.0298), vec3(0.2904, 0.9540, 0.0203),
  vec3(0.3597, 0.9803, 0.0134), vec3(0.4334, 0.9950, 0.0087), vec3(0.5121, 1.0000, 0.0057),
  vec3(0.5945, 0.9950, 0.0039), vec3(0.6784, 0.9786, 0.0027), vec3(0.7621, 0.9520, 0.0021),
  vec3(0.8425, 0.9154, 0.0018), vec3(0.9163, 0.8700, 0.0017), vec3(0.9786, 0.8163, 0.0014),
  vec3(1.0263, 0.7570, 0.0011), vec3(1.0567, 0.6949, 0.0010), vec3(1.0622, 0.6310, 0.0008),
  vec3(1.0456, 0.5668, 0.0006), vec3(1.0026, 0.5030, 0.0003), vec3(0.9384, 0.4412, 0.0002),
  vec3(0.8544, 0.3810, 0.0002), vec3(0.7514, 0.3210, 0.0001), vec3(0.6424, 0.2650, 0.0000),
  vec3(0.5419, 0.2170, 0.0000), vec3(0.4479, 0.1750, 0.0000), vec3(0.3608, 0.1382, 0.0000),
  vec3(0.2835, 0.1070, 0.0000), vec3(0.2187, 0.0816, 0.0000), vec3(0.1649, 0.0610, 0.0000),
  vec3(0.1212, 0.0446, 0.0000), vec3(0.0874, 0.0320, 0.0000), vec3(0.0636, 0.0232, 0.0000),
  vec3(0.0468, 0.0170, 0.0000), vec3(0.0329, 0.0119, 0.0000), vec3(0.0227, 0.0082, 0.0000),
  vec3(0.0158, 0.0057, 0.0000), vec3(0.0114, 0.0041, 0.0000), vec3(0.0081, 0.0029, 0.0000),
  vec3(0.0058, 0.0021, 0.0000), vec3(0.0041, 0.0015, 0.0000), vec3(0.0029, 0.0010, 0.0000),
  vec3(0.0020, 0.0007, 0.0000), vec3(0.0014, 0.0005, 0.0000), vec3(0.0010, 0.0004, 0.0000),
  vec3(0.0007, 0.0002, 0.0000), vec3(0.0005, 0.0002, 0.0000), vec3(0.0003, 0.0001, 0.0000),
  vec3(0.0002, 0.0001, 0.0000), vec3(0.0002, 0.0001, 0.0000), vec3(0.0001, 0.0000, 0.0000),
  vec3(0.0001, 0.0000, 0.0000), vec3(0.0001, 0.0000, 0.0000), vec3(0.0000, 0.0000, 0.0000));

vec3 node_color_wavelength(float nm)
{
  float x = (nm - 380.0) * 0.2;
  int i = int(x);        /* truncated towards 0 like float_to_int: 375..380 nm extrapolate */
  if (i < 0 || i >= 80) {
    return vec3(0.0);
  }
  vec3 xyz = mix(node_color_cie[i], node_color_cie[i + 1], x - float(i));
  /* XYZ → linear Rec.709, from the Rec.709 primaries and D65 */
  mat3 m = mat3(vec3(3.240969942, -0.969243636, 0.05563008),
                vec3(-1.537383178, 1.875967502, -0.203976959),
                vec3(-0.49861076, 0.041555057, 1.056971514));
  return max(m * xyz * (1.0 / 2.52), vec3(0.0));
}

/* RGB to BW: Cycles' linear_rgb_to_gray, its luminance row (rgb_to_y) for the default config's
 * Linear Rec.709 as Cycles 5.0 reports it (measured: the node on pure red, green and blue) */
float node_color_luminance(vec3 c)
{
  return dot(c, vec3(0.21263912, 0.71516913, 0.07219276));
}

/* ---- HSV / HSL (util/color.h) ---------------------------------------------------------------- */

vec3 node_color_rgb_to_hsv(vec3 c)
{
  float cmax = max(c.r, max(c.g, c.b));
  float cmin = min(c.r, min(c.g, c.b));
  float delta = cmax - cmin;
  float s = cmax != 0.0 ? delta / cmax : 0.0;
  float h = 0.0;
  if (s != 0.0) {
    vec3 k = (vec3(cmax) - c) / delta;
    if (c.r == cmax) {
      h = k.b - k.g;
    }
    else if (c.g == cmax) {
      h = 2.0 + k.r - k.b;
    }
    else {
      h = 4.0 + k.g - k.r;
    }
    h /= 6.0;
    if (h < 0.0) {
      h += 1.0;
    }
  }
  return vec3(h, s, cmax);
}

vec3 node_color_hsv_to_rgb(vec3 hsv)
{
  float h = hsv.x, s = hsv.y, v = hsv.z;
  if (s == 0.0) {
    return vec3(v);
  }
  if (h == 1.0) {
    h = 0.0;
  }
  h *= 6.0;
  float i = floor(h);
  float f = h - i;
  float p = v * (1.0 - s);
  float q = v * (1.0 - s * f);
  float t = v * (1.0 - s * (1.0 - f));
  if (i == 0.0) {
    return vec3(v, t, p);
  }
  if (i == 1.0) {
    return vec3(q, v, p);
  }
  if (i == 2.0) {
    return vec3(p, v, t);
  }
  if (i == 3.0) {
    return vec3(p, q, v);
  }
  if (i == 4.0) {
    return vec3(t, p, v);
  }
  return vec3(v, p, q);
}

vec3 node_color_rgb_to_hsl(vec3 c)
{
  float cmax = max(c.r, max(c.g, c.b));
  float cmin = min(c.r, min(c.g, c.b));
  float l = min(1.0, (cmax + cmin) / 2.0);
  float h = 0.0, s = 0.0;
  if (cmax != cmin) {
    float d = cmax - cmin;
    s = l > 0.5 ? d / (2.0 - cmax - cmin) : d / (cmax + cmin);
    if (cmax == c.r) {
      h = (c.g - c.b) / d + (c.g < c.b ? 6.0 : 0.0);
    }
    else if (cmax == c.g) {
      h = (c.b - c.r) / d + 2.0;
    }
    else {
      h = (c.r - c.g) / d + 4.0;
    }
  }
  return vec3(h / 6.0, s, l);
}

vec3 node_color_hsl_to_rgb(vec3 hsl)
{
  float h6 = hsl.x * 6.0;
  vec3 n = clamp(vec3(abs(h6 - 3.0) - 1.0, 2.0 - abs(h6 - 2.0), 2.0 - abs(h6 - 4.0)), 0.0, 1.0);
  float chroma = (1.0 - abs(2.0 * hsl.z - 1.0)) * hsl.y;
  return (n - 0.5) * chroma + hsl.z;
}

/* ---- mix blend modes (color_util.h svm_mix_*): t the factor, a = A (Color1), b = B ------------- */

vec3 node_color_blend_mix(float t, vec3 a, vec3 b)
{
  return mix(a, b, t);
}

vec3 node_color_blend_add(float t, vec3 a, vec3 b)
{
  return mix(a, a + b, t);
}

vec3 node_color_blend_multiply(float t, vec3 a, vec3 b)
{
  return mix(a, a * b, t);
}

vec3 node_color_blend_screen(float t, vec3 a, vec3 b)
{
  return 1.0 - (vec3(1.0 - t) + t * (1.0 - b)) * (1.0 - a);
}

float node_color_overlay1(float t, float a, float b)
{
  return a < 0.5 ? a * (1.0 - t + 2.0 * t * b) : 1.0 - (1.0 - t + 2.0 * t * (1.0 - b)) * (1.0 - a);
}

vec3 node_color_blend_overlay(float t, vec3 a, vec3 b)
{
  return vec3(node_color_overlay1(t, a.r, b.r), node_color_overlay1(t, a.g, b.g), node_color_overlay1(t, a.b, b.b));
}

vec3 node_color_blend_subtract(float t, vec3 a, vec3 b)
{
  return mix(a, a - b, t);
}

float node_color_divide1(float t, float a, float b)
{
  return b != 0.0 ? (1.0 - t) * a + t * a / b : a;
}

vec3 node_color_blend_divide(float t, vec3 a, vec3 b)
{
  return vec3(node_color_divide1(t, a.r, b.r), node_color_divide1(t, a.g, b.g), node_color_divide1(t, a.b, b.b));
}

vec3 node_color_blend_difference(float t, vec3 a, vec3 b)
{
  return mix(a, abs(a - b), t);
}

vec3 node_color_blend_exclusion(float t, vec3 a, vec3 b)
{
  return max(mix(a, a + b - 2.0 * a * b, t), vec3(0.0));
}

vec3 node_color_blend_darken(float t, vec3 a, vec3 b)
{
  return mix(a, min(a, b), t);
}

vec3 node_color_blend_lighten(float t, vec3 a, vec3 b)
{
  return mix(a, max(a, b), t);
}

float node_color_dodge1(float t, float a, float b)
{
  if (a == 0.0) {
    return a;
  }
  float d = 1.0 - t * b;
  return d <= 0.0 ? 1.0 : min(a / d, 1.0);
}

vec3 node_color_blend_dodge(float t, vec3 a, vec3 b)
{
  return vec3(node_color_dodge1(t, a.r, b.r), node_color_dodge1(t, a.g, b.g), node_color_dodge1(t, a.b, b.b));
}

float node_color_burn1(float t, float a, float b)
{
  float d = 1.0 - t + t * b;
  return d <= 0.0 ? 0.0 : clamp(1.0 - (1.0 - a) / d, 0.0, 1.0);
}

vec3 node_color_blend_burn(float t, vec3 a, vec3 b)
{
  return vec3(node_color_burn1(t, a.r, b.r), node_color_burn1(t, a.g, b.g), node_color_burn1(t, a.b, b.b));
}

vec3 node_color_blend_hue(float t, vec3 a, vec3 b)
{
  vec3 hb = node_color_rgb_to_hsv(b);
  if (hb.y == 0.0) {
    return a;
  }
  vec3 h = node_color_rgb_to_hsv(a);
  h.x = hb.x;
  return mix(a, node_color_hsv_to_rgb(h), t);
}

vec3 node_color_blend_saturation(float t, vec3 a, vec3 b)
{
  vec3 h = node_color_rgb_to_hsv(a);
  if (h.y == 0.0) {
    return a;
  }
  h.y = (1.0 - t) * h.y + t * node_color_rgb_to_hsv(b).y;
  return node_color_hsv_to_rgb(h);
}

vec3 node_color_blend_value(float t, vec3 a, vec3 b)
{
  vec3 h = node_color_rgb_to_hsv(a);
  h.z = (1.0 - t) * h.z + t * node_color_rgb_to_hsv(b).z;
  return node_color_hsv_to_rgb(h);
}

vec3 node_color_blend_color(float t, vec3 a, vec3 b)
{
  vec3 hb = node_color_rgb_to_hsv(b);
  if (hb.y == 0.0) {
    return a;
  }
  vec3 h = node_color_rgb_to_hsv(a);
  h.xy = hb.xy;
  return mix(a, node_color_hsv_to_rgb(h), t);
}

vec3 node_color_blend_soft_light(float t, vec3 a, vec3 b)
{
  vec3 scr = 1.0 - (1.0 - b) * (1.0 - a);
  return (1.0 - t) * a + t * ((1.0 - a) * b * a + a * scr);
}

/* Cycles' linear light: A + t·(2B − 1) (not a mix towards the blend) */
vec3 node_color_blend_linear_light(float t, vec3 a, vec3 b)
{
  return a + t * (2.0 * b - 1.0);
}

/* ---- colour adjustments ------------------------------------------------------------------------ */

/* Hue/Saturation/Value (hsv.h): hue shifted (0.5 = none), saturation scaled and clamped to 1,
 * value scaled, mixed by fac with the input, negatives clamped */
vec3 node_color_hue_sat(float hue, float sat, float val, float fac, vec3 c)
{
  vec3 h = node_color_rgb_to_hsv(c);
  float x = h.x + hue + 0.5;
  h.x = x - floor(x);
  h.y = clamp(h.y * sat, 0.0, 1.0);
  h.z *= val;
  vec3 o = node_color_hsv_to_rgb(h);
  return max(fac * o + (1.0 - fac) * c, vec3(0.0));
}

/* Brightness/Contrast (color_util.h svm_brightness_contrast) */
vec3 node_color_bright_contrast(vec3 c, float bright, float contrast)
{
  float a = 1.0 + contrast;
  float b = bright - contrast * 0.5;
  return max(a * c + b, vec3(0.0));
}

/* Gamma (math_util.h svm_math_gamma_color): positive components raised to gamma; gamma 0 = white */
vec3 node_color_gamma(vec3 c, float g)
{
  if (g == 0.0) {
    return vec3(1.0);
  }
  return vec3(c.r > 0.0 ? pow(c.r, g) : c.r, c.g > 0.0 ? pow(c.g, g) : c.g, c.b > 0.0 ? pow(c.b, g) : c.b);
}

vec3 node_color_invert(float fac, vec3 c)
{
  return fac * (1.0 - c) + (1.0 - fac) * c;
}
