"""Pure-numpy core of VSGL (Virtual Spherical Gaussian Lights, Tokuyoshi PG2015).

Nothing here imports ``bpy``, ``gpu`` or ``mathutils``: every function maps plain arrays to plain
arrays, so the float64 path is the oracle the Blender engine and the GLSL backend are tested against.

Conventions (written down once, converted at the Blender boundary)
------------------------------------------------------------------
* World space is right-handed, in scene units (Blender metres by default). Directions are unit
  3-vectors in the last axis of an array (``shape (..., 3)``).
* Radiance is in W/(sr·m²), radiant intensity in W/sr, flux in W. A Blender point or spot light of
  power P watts has intensity I = P/(4π) W/sr times its colour; a sun of strength S gives irradiance
  S W/m² at normal incidence (blender-5.md §7).
* An RSM texel is one virtual point light (VPL); its *incident* flux Φ_in (RGB) is computed by the
  light model (:mod:`.lights`), its reflected power is ρ·Φ_in (vsgl-math.md §2.2).
* Images passed to/from Blender are rows bottom-to-top; the core is agnostic (flat pixel arrays).
* SG: ``G(ω; ξ, η) = exp(η(ω·ξ − 1))`` (peak 1), evaluated in the stable ``exp(-η/2 |ω−ξ|²)`` form.
  Amplitudes of SG products are carried as logarithms (``log_a ≤ 0``).
* Sharpness is clamped at ``SHARPNESS_MAX = 2**41`` everywhere (vsgl-math.md H1).

Modules
-------
numerics   stable scalar helpers (expm1/x, erfc, guarded normalisation, tangent frames)
sg         SG / vMF toolbox (supplement Eq. 1; vsgl-math.md §3.1–§3.6)
asg        anisotropic SG toolbox (Xu et al. 2013; supplement Eq. 2)
brdf       the exact GGX / Phong microfacet BRDFs used by the references
lobes      first-bounce reflection lobes (ASG / SG / NDF-filtering setup) and VPL lobes
lights     per-texel incident flux for spot, point-face and sun RSMs
vsgl       VSGL generation from RSM arrays: moments, clustering, parameters (§2)
shading    one-bounce indirect radiance from a VSGL set at G-buffer pixels (§4)
reference  brute-force VPL sum and dense quadrature integrators (the oracles)
metrics    image error metrics (relMSE, RMSE)
"""
