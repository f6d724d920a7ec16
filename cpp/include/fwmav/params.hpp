// Vehicle parameters for the fwmav engine. All quantities are SI (m, kg, s, rad, N, V, A, W, K/°C).
// The Python layer (fwmav_swarm.vehicle) derives these from the YAML vehicle file, where every
// value carries its unit and its source in the thesis. The fields themselves are declared once, in
// fields.hpp.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fwmav/fields.hpp"

namespace fwmav {

// Operating mode of one vehicle (FWMAV_MODES).
enum class Mode : int {
#define FWMAV_X(cpp, pyname, value, doc) cpp = value,
  FWMAV_MODES(FWMAV_X)
#undef FWMAV_X
};

// Wing model of one wing (FWMAV_WING_MODELS).
enum class WingModel : int {
#define FWMAV_X(cpp, pyname, value, doc) cpp = value,
  FWMAV_WING_MODELS(FWMAV_X)
#undef FWMAV_X
};

// Physical effects beyond the thesis's baseline model (FWMAV_EFFECTS), indices into Effects'
// arrays. The enumerators carry the Python library's stable names: effect::gearbox_wear.
namespace effect {
enum Id : int {
#define FWMAV_X(name, doc) name,
  FWMAV_EFFECTS(FWMAV_X)
#undef FWMAV_X
  count
};
}  // namespace effect
using Effect = effect::Id;
constexpr int kNumEffects = effect::count;

struct Effects {
  std::array<int, kNumEffects> on{};                    // 0/1 per effect
  std::array<double, kNumEffects> p0{};                 // first parameter
  std::array<double, kNumEffects> p1{};                 // second parameter
};

// Event bits reported per vehicle, sticky until cleared (FWMAV_EVENTS).
enum EventBits : std::int32_t {
#define FWMAV_X(cpp, pyname, bit, doc) cpp = bit,
  FWMAV_EVENTS(FWMAV_X)
#undef FWMAV_X
};

// Parameters of one vehicle: one member per row of FWMAV_PARAM_FIELDS (name, type, unit and
// default are declared there), plus the effect switches.
struct VehicleParams {
#define FWMAV_X(type, name, unit, doc, ...) type name = __VA_ARGS__;
  FWMAV_PARAM_FIELDS(FWMAV_X)
#undef FWMAV_X
  Effects effects;
};

}  // namespace fwmav
