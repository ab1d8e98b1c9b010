// FittedWorldJob: the fitted clip's world pose from its decoded float form (fitted_fast_form.cpp),
// 4 lanes per SSE2 vector (x86-64 baseline, no -march flags): spline values of every non-root
// channel, sin/cos of every half angle, 4 local rotations at once, then per bone the world
// quaternion and tip in float relative to the root origin, which is added back in double.

#include <emmintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

#include <glm/gtc/quaternion.hpp>

#include "axis_quaternion.hpp"
#include "fast_sincos.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {

namespace {

// sin and cos of 4 floats: reduction by pi/2 in three parts (Cody-Waite), minimax polynomials
// on [-pi/4, pi/4] (Cephes sinf/cosf), quadrant by swapping and sign flips. Absolute error
// ~1e-7 for |x| < 1e4.
inline void sincos4(__m128 x, __m128& sin_out, __m128& cos_out) noexcept {
  const __m128i k = _mm_cvtps_epi32(_mm_mul_ps(x, _mm_set1_ps(2.0f / std::numbers::pi_v<float>)));
  const __m128 kf = _mm_cvtepi32_ps(k);
  __m128 r = _mm_sub_ps(x, _mm_mul_ps(kf, _mm_set1_ps(1.5703125f)));
  r = _mm_sub_ps(r, _mm_mul_ps(kf, _mm_set1_ps(4.837512969970703125e-4f)));
  r = _mm_sub_ps(r, _mm_mul_ps(kf, _mm_set1_ps(7.54978995489188216e-8f)));
  const __m128 z = _mm_mul_ps(r, r);
  __m128 s =
      _mm_add_ps(_mm_set1_ps(8.3321608736e-3f), _mm_mul_ps(z, _mm_set1_ps(-1.9515295891e-4f)));
  s = _mm_add_ps(_mm_set1_ps(-1.6666654611e-1f), _mm_mul_ps(z, s));
  s = _mm_add_ps(r, _mm_mul_ps(_mm_mul_ps(r, z), s));
  __m128 c = _mm_add_ps(_mm_set1_ps(-1.388731625493765e-3f),
                        _mm_mul_ps(z, _mm_set1_ps(2.443315711809948e-5f)));
  c = _mm_add_ps(_mm_set1_ps(4.166664568298827e-2f), _mm_mul_ps(z, c));
  c = _mm_add_ps(_mm_sub_ps(_mm_set1_ps(1.0f), _mm_mul_ps(_mm_set1_ps(0.5f), z)),
                 _mm_mul_ps(_mm_mul_ps(z, z), c));
  const __m128 swap =
      _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_and_si128(k, _mm_set1_epi32(1)), _mm_set1_epi32(1)));
  const __m128 sin_sign = _mm_castsi128_ps(_mm_slli_epi32(_mm_and_si128(k, _mm_set1_epi32(2)), 30));
  const __m128 cos_sign = _mm_castsi128_ps(
      _mm_slli_epi32(_mm_and_si128(_mm_add_epi32(k, _mm_set1_epi32(1)), _mm_set1_epi32(2)), 30));
  sin_out = _mm_xor_ps(_mm_or_ps(_mm_and_ps(swap, c), _mm_andnot_ps(swap, s)), sin_sign);
  cos_out = _mm_xor_ps(_mm_or_ps(_mm_and_ps(swap, s), _mm_andnot_ps(swap, c)), cos_sign);
}

// Quaternions as (x, y, z, w). e_a * q for the unit vector quaternion e_a: a signed shuffle.
template <int Axis>
inline __m128 unit_times(__m128 q) noexcept {
  if constexpr (Axis == 0)  // (w, -z, y, -x)
    return _mm_xor_ps(_mm_shuffle_ps(q, q, _MM_SHUFFLE(0, 1, 2, 3)),
                      _mm_castsi128_ps(_mm_set_epi32(INT32_MIN, 0, INT32_MIN, 0)));
  else if constexpr (Axis == 1)  // (z, w, -x, -y)
    return _mm_xor_ps(_mm_shuffle_ps(q, q, _MM_SHUFFLE(1, 0, 3, 2)),
                      _mm_castsi128_ps(_mm_set_epi32(INT32_MIN, INT32_MIN, 0, 0)));
  else  // (-y, x, w, -z)
    return _mm_xor_ps(_mm_shuffle_ps(q, q, _MM_SHUFFLE(2, 3, 0, 1)),
                      _mm_castsi128_ps(_mm_set_epi32(INT32_MIN, 0, 0, INT32_MIN)));
}

template <int Lane>
inline __m128 broadcast(__m128 v) noexcept {
  return _mm_shuffle_ps(v, v, _MM_SHUFFLE(Lane, Lane, Lane, Lane));
}

// p * q = (p.w + p.x e_x + p.y e_y + p.z e_z) q.
inline __m128 quat_mul(__m128 p, __m128 q) noexcept {
  __m128 r = _mm_mul_ps(broadcast<3>(p), q);
  r = _mm_add_ps(r, _mm_mul_ps(broadcast<0>(p), unit_times<0>(q)));
  r = _mm_add_ps(r, _mm_mul_ps(broadcast<1>(p), unit_times<1>(q)));
  return _mm_add_ps(r, _mm_mul_ps(broadcast<2>(p), unit_times<2>(q)));
}

inline __m128 yzx(__m128 v) noexcept { return _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 0, 2, 1)); }

// a x b in lanes 0..2; lane 3 is a.w * b.w - a.w * b.w (0 for the vectors used here).
inline __m128 cross(__m128 a, __m128 b) noexcept {
  return yzx(_mm_sub_ps(_mm_mul_ps(a, yzx(b)), _mm_mul_ps(yzx(a), b)));
}

// q v q^-1 for a unit q and v.w = 0: v + w t + u x t with t = 2 u x v.
inline __m128 rotate(__m128 q, __m128 v) noexcept {
  const __m128 t = cross(q, _mm_add_ps(v, v));
  return _mm_add_ps(_mm_add_ps(v, _mm_mul_ps(broadcast<3>(q), t)), cross(q, t));
}

inline __m128 load3(const float* v) noexcept { return _mm_loadu_ps(v); }

// The root's local pose, exactly as FittedSampleJob computes it (double, quantized form).
// The root's local pose, exactly as FittedSampleJob computes it (double, quantized form).
LocalPose root_local(const Skeleton& skeleton, const QuantizedChannels& channels,
                     const FittedClip::BonePlan& plan, std::span<const Dof> dofs,
                     const auto& affine, double t) noexcept {
  glm::dvec3 translation(0.0);
  glm::dvec3 half_angles(0.0);
  LocalPose local;
  for (std::size_t k = 0; k < plan.channel_count; ++k) {
    const std::size_t c = plan.channel_offset + k;
    const double value = affine[c].offset + affine[c].scale * channels.blend(c, t);
    const Dof dof = dofs[c];
    if (is_angle(dof))
      half_angles[detail::dof_axis(dof)] += value;
    else if (dof == Dof::l)
      local.added_length += value;
    else
      translation[detail::dof_axis(dof)] += value;
  }
  const RootConstants& root = skeleton.root();
  glm::dquat rotation(1.0, 0.0, 0.0, 0.0);
  for (const char letter : root.axis_order) {
    const int axis = axis_index(letter);
    rotation = detail::rotate_about_axis(axis, detail::fast_sincos(half_angles[axis]), rotation);
  }
  local.rotation = root.orientation * rotation;
  local.translation = root.position + translation;
  return local;
}

}  // namespace

bool FittedWorldJob::Validate() const {
  return clip != nullptr && clip->fast_.usable && std::isfinite(time) &&
         output.size() == clip->bone_count();
}

namespace {

// Doubles are stored in pairs: x, y then z, w (GLM_FORCE_XYZW_ONLY).
static_assert(offsetof(glm::dquat, x) == 0 && offsetof(glm::dquat, y) == 8 &&
              offsetof(glm::dquat, z) == 16 && offsetof(glm::dquat, w) == 24);
static_assert(offsetof(glm::dvec3, y) == 8 && offsetof(glm::dvec3, z) == 16);

// (x, y) and (z) of a float vector plus a double base, stored as three doubles.
inline void store_position(__m128 relative, __m128d base_xy, __m128d base_z, glm::dvec3& out) {
  _mm_storeu_pd(&out.x, _mm_add_pd(_mm_cvtps_pd(relative), base_xy));
  _mm_store_sd(&out.z, _mm_add_pd(_mm_cvtps_pd(_mm_movehl_ps(relative, relative)), base_z));
}

// 1. Every lane's spline value and the sin and cos of it, four lanes per step. Three passes
// rather than one: each step is a long dependent chain, and short loop bodies let the
// out-of-order core overlap many of them. (A template over the clip's private FastForm; kept
// inline so the arrays stay where the job put them.)
template <typename FastForm>
[[gnu::always_inline]] inline void lane_values(const FastForm& fast, double t, std::int32_t* first,
                                               float* xs, float* values, float* sines,
                                               float* cosines) {
  const std::size_t lanes = fast.first_point.size();
  const __m128d td = _mm_set1_pd(t);
  // Span and position in double: a float u (up to ~1e3) would be off by ~3e-5 of a span, too
  // much where a span's control points differ by a lot.
  for (std::size_t l = 0; l < lanes; l += 2) {
    __m128d u = _mm_mul_pd(td, _mm_loadu_pd(fast.spans_per_second.data() + l));
    u = _mm_min_pd(_mm_max_pd(u, _mm_setzero_pd()), _mm_loadu_pd(fast.end.data() + l));
    const __m128d j =
        _mm_min_pd(_mm_cvtepi32_pd(_mm_cvttpd_epi32(u)), _mm_loadu_pd(fast.last_span.data() + l));
    const __m128i index = _mm_add_epi32(
        _mm_cvttpd_epi32(j),
        _mm_loadl_epi64(reinterpret_cast<const __m128i*>(fast.first_point.data() + l)));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(first + l), index);
    _mm_storel_pi(reinterpret_cast<__m64*>(xs + l), _mm_cvtpd_ps(_mm_sub_pd(u, j)));
  }
  const float* points = fast.points.data();
  for (std::size_t g = 0; g < lanes; g += 4) {
    __m128 p0 = _mm_loadu_ps(points + first[g]);
    __m128 p1 = _mm_loadu_ps(points + first[g + 1]);
    __m128 p2 = _mm_loadu_ps(points + first[g + 2]);
    __m128 p3 = _mm_loadu_ps(points + first[g + 3]);
    _MM_TRANSPOSE4_PS(p0, p1, p2, p3);  // now p_k holds control point j + k of each lane
    // Uniform cubic basis (1-x)^3, 3x^3-6x^2+4, -3x^3+3x^2+3x+1, x^3, all over 6.
    const __m128 x = _mm_load_ps(xs + g);
    const __m128 one = _mm_set1_ps(1.0f);
    const __m128 three = _mm_set1_ps(3.0f);
    const __m128 x2 = _mm_mul_ps(x, x);
    const __m128 x3 = _mm_mul_ps(x2, x);
    const __m128 w = _mm_sub_ps(one, x);
    const __m128 b0 = _mm_mul_ps(_mm_mul_ps(w, w), w);
    const __m128 b1 =
        _mm_add_ps(_mm_mul_ps(three, _mm_sub_ps(x3, _mm_add_ps(x2, x2))), _mm_set1_ps(4.0f));
    const __m128 b2 = _mm_add_ps(_mm_mul_ps(three, _mm_add_ps(_mm_sub_ps(x2, x3), x)), one);
    const __m128 v = _mm_add_ps(_mm_add_ps(_mm_mul_ps(b0, p0), _mm_mul_ps(b1, p1)),
                                _mm_add_ps(_mm_mul_ps(b2, p2), _mm_mul_ps(x3, p3)));
    _mm_store_ps(values + g, _mm_mul_ps(v, _mm_set1_ps(1.0f / 6.0f)));
  }
  for (std::size_t g = 0; g < lanes; g += 4) {
    __m128 s;
    __m128 c;
    sincos4(_mm_load_ps(values + g), s, c);
    _mm_store_ps(sines + g, s);
    _mm_store_ps(cosines + g, c);
  }
}

// 2. Local rotations, four bones at a time: (c + s e_axis) * q per slot, then the vector
// part turned by each bone's axis matrix (axis * R * axis^-1).
template <typename FastForm>
[[gnu::always_inline]] inline void local_rotations(const FastForm& fast, const float* sines,
                                                   const float* cosines, __m128* locals) {
  for (const auto& group : fast.groups) {
    __m128 qw = _mm_set1_ps(1.0f);
    __m128 qx = _mm_setzero_ps();
    __m128 qy = _mm_setzero_ps();
    __m128 qz = _mm_setzero_ps();
    for (std::uint32_t k = 0; k < group.slots; ++k) {
      const __m128 s = _mm_load_ps(sines + group.first_lane + 4 * k);
      const __m128 c = _mm_load_ps(cosines + group.first_lane + 4 * k);
      __m128 w;
      __m128 x;
      __m128 y;
      __m128 z;
      switch (group.axis[k]) {
        case 0:
          w = _mm_sub_ps(_mm_mul_ps(c, qw), _mm_mul_ps(s, qx));
          x = _mm_add_ps(_mm_mul_ps(c, qx), _mm_mul_ps(s, qw));
          y = _mm_sub_ps(_mm_mul_ps(c, qy), _mm_mul_ps(s, qz));
          z = _mm_add_ps(_mm_mul_ps(c, qz), _mm_mul_ps(s, qy));
          break;
        case 1:
          w = _mm_sub_ps(_mm_mul_ps(c, qw), _mm_mul_ps(s, qy));
          x = _mm_add_ps(_mm_mul_ps(c, qx), _mm_mul_ps(s, qz));
          y = _mm_add_ps(_mm_mul_ps(c, qy), _mm_mul_ps(s, qw));
          z = _mm_sub_ps(_mm_mul_ps(c, qz), _mm_mul_ps(s, qx));
          break;
        default:
          w = _mm_sub_ps(_mm_mul_ps(c, qw), _mm_mul_ps(s, qz));
          x = _mm_sub_ps(_mm_mul_ps(c, qx), _mm_mul_ps(s, qy));
          y = _mm_add_ps(_mm_mul_ps(c, qy), _mm_mul_ps(s, qx));
          z = _mm_add_ps(_mm_mul_ps(c, qz), _mm_mul_ps(s, qw));
          break;
      }
      qw = w;
      qx = x;
      qy = y;
      qz = z;
    }
    const auto m = [&](int i) { return _mm_loadu_ps(group.matrix[i]); };
    __m128 lx =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(m(0), qx), _mm_mul_ps(m(3), qy)), _mm_mul_ps(m(6), qz));
    __m128 ly =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(m(1), qx), _mm_mul_ps(m(4), qy)), _mm_mul_ps(m(7), qz));
    __m128 lz =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(m(2), qx), _mm_mul_ps(m(5), qy)), _mm_mul_ps(m(8), qz));
    _MM_TRANSPOSE4_PS(lx, ly, lz, qw);  // now one (x, y, z, w) per bone
    locals[group.bone[0]] = lx;
    locals[group.bone[1]] = ly;
    locals[group.bone[2]] = lz;
    locals[group.bone[3]] = qw;
  }
}

}  // namespace

bool FittedWorldJob::Run() const {
  if (!Validate()) return false;
  const FittedClip::FastForm& fast = clip->fast_;
  const double t = std::clamp(time, 0.0, clip->duration());

  alignas(16) std::int32_t first[kFastMaxLanes];
  alignas(16) float xs[kFastMaxLanes];
  alignas(16) float values[kFastMaxLanes];
  alignas(16) float sines[kFastMaxLanes];
  alignas(16) float cosines[kFastMaxLanes];
  lane_values(fast, t, first, xs, values, sines, cosines);
  alignas(16) __m128 locals[kFastMaxBones + 1];
  local_rotations(fast, sines, cosines, locals);

  // 3. The root in double; the other bones in float relative to the root origin, parents first.
  const FittedClip::BonePlan& root_plan = clip->plan_[fast.root_plan];
  const LocalPose root = root_local(clip->skeleton_, clip->channels_, root_plan,
                                    clip->skeleton_.channel_dofs(), clip->affine_, t);
  const BoneConstants& root_bone = clip->skeleton_.bone(root_plan.bone);
  WorldPose& root_world = output[root_plan.bone];
  root_world.rotation = root.rotation;
  root_world.origin = root.translation;
  const glm::dvec3 root_tip_offset =
      root.rotation * (root_bone.direction * (root_bone.length + root.added_length));
  root_world.tip = root.translation + root_tip_offset;
  const __m128d base_xy = _mm_setr_pd(root.translation.x, root.translation.y);
  const __m128d base_z = _mm_set_sd(root.translation.z);

  alignas(16) __m128 rotations[kFastMaxBones];
  alignas(16) __m128 tips[kFastMaxBones];
  rotations[root_plan.bone] =
      _mm_setr_ps(static_cast<float>(root.rotation.x), static_cast<float>(root.rotation.y),
                  static_cast<float>(root.rotation.z), static_cast<float>(root.rotation.w));
  tips[root_plan.bone] =
      _mm_setr_ps(static_cast<float>(root_tip_offset.x), static_cast<float>(root_tip_offset.y),
                  static_cast<float>(root_tip_offset.z), 0.0f);
  for (const FittedClip::FastBone& bone : fast.bones) {
    const __m128 parent_rotation = rotations[bone.parent];
    const __m128 rotation =
        bone.has_rotation ? quat_mul(parent_rotation, locals[bone.bone]) : parent_rotation;
    __m128 origin = tips[bone.parent];
    if (bone.has_translation) {
      __m128 translation = _mm_setzero_ps();
      for (int i = 0; i < 3; ++i) {
        if (bone.translation_lane[i] < 0) continue;
        translation = _mm_add_ps(
            translation,
            _mm_mul_ps(load3(bone.axis[i]), _mm_set1_ps(values[bone.translation_lane[i]])));
      }
      origin = _mm_add_ps(origin, rotate(parent_rotation, translation));
    }
    const float length = bone.length + (bone.length_lane < 0 ? 0.0f : values[bone.length_lane]);
    const __m128 tip = _mm_add_ps(
        origin, rotate(rotation, _mm_mul_ps(load3(bone.direction), _mm_set1_ps(length))));
    rotations[bone.bone] = rotation;
    tips[bone.bone] = tip;

    WorldPose& world = output[bone.bone];
    _mm_storeu_pd(&world.rotation.x, _mm_cvtps_pd(rotation));
    _mm_storeu_pd(&world.rotation.z, _mm_cvtps_pd(_mm_movehl_ps(rotation, rotation)));
    // Float lanes leave |q| off by ~1e-7; SPEC 4.2 promises unit quaternions on the wire.
    world.rotation = glm::normalize(world.rotation);
    store_position(origin, base_xy, base_z, world.origin);
    store_position(tip, base_xy, base_z, world.tip);
  }
  return true;
}

}  // namespace mocap::motion
