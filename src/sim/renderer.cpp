#include "divsnav/sim/renderer.h"

#include <algorithm>

namespace divsnav::sim {

struct Renderer::State {
  CameraModel camera;
};

Renderer::Renderer() = default;
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

bool Renderer::configure(const World&, const CameraModel& camera, const Conditions& conditions,
                         std::string* error) {
  if (auto e = camera.validate()) {
    if (error != nullptr)
      *error = *e;
    return false;
  }
  if (auto e = conditions.validate()) {
    if (error != nullptr)
      *error = *e;
    return false;
  }
  state_ = std::make_unique<State>();
  state_->camera = camera;
  return true;
}

bool Renderer::render(const Pose2D&, double, std::span<std::uint8_t> out) {
  if (!state_ ||
      out.size() != static_cast<std::size_t>(state_->camera.width) * state_->camera.height) {
    return false;
  }
  std::fill(out.begin(), out.end(), std::uint8_t{128});
  return true;
}

const CameraModel& Renderer::camera() const {
  static const CameraModel kDefault;
  return state_ ? state_->camera : kDefault;
}

bool Renderer::configured() const {
  return state_ != nullptr;
}

}  // namespace divsnav::sim
