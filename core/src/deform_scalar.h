// Private to hair::core: the scalar paths of deformation, everything the SIMD blend kernel does
// not do. The guides are read from the node's own state (GuideState, GuideMotion); every SPEC
// step after the reading is the reference deformer's function (reference/deform_reference.h),
// so that each step exists once outside the kernel: the twisted case (guides with `twist` or the
// twist parameter), the blended guide of the debug geometry and the rare fallback of length
// preservation that needs T_B.
#pragma once

#include <span>

#include "hair/deform.h"
#include "reference/deform_reference.h"

namespace hair::scalar {

/// Guide `g` of `state` read at `u` (SPEC §3) as the reference reads its own guides: between
/// points linearly, past the tip on the state's extension, with `motion` (may be null)
/// interpolated or carried rigidly from the tip.
reference::GuideReading read_guide(const GuideRest& rest, const GuideState& state,
                                   const GuideMotion* motion, int g, double u);

/// The blended guide of curve `c` at its point `j` (SPEC §3) in `anim`: B_rest is the point's
/// rest position minus its binding offset; the twist sums the guides' twist attribute (per
/// `twist_extension`) and the twist parameter. `r_past_tip`, when given, tells whether any guide
/// was read past its tip.
reference::BlendedGuide blend_point(const CurveSet& groom_rest, const Capture& capture,
                                    const Binding& binding, const GuideRest& guides,
                                    const GuideState& anim, const GuideMotion* motion,
                                    const Params& params, int c, int j, bool* r_past_tip = nullptr);

/// deform_groom for every curve through blend_point and reference::deform_curve (the twisted
/// case): same outputs and statistics, parallel over curves, bit-identical for any thread count.
void deform_groom_scalar(const DeformInputs& in, const DeformOutputs& to);

}  // namespace hair::scalar
