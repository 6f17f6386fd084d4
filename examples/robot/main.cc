// my-robot: a template robot for an IAC stack (docs/robots.md). It serves a
// toy one-dimensional world: one motor command m in [-1, 1], one sensor s in
// [-1, 1], and s(t+1) depends on m alone, differently in three zones of m:
//
//   m < -1/3          s(t+1) is noise, uniform in [-1, 1]   (nothing to learn)
//   -1/3 <= m < 1/3   s(t+1) = 3 m                          (easy)
//   m >= 1/3          s(t+1) = 0.8 sin(6 pi m)              (learnable, harder)
//
// so that IAC, which acts where it expects to learn the most, first takes to
// the easy zone, then to the harder one, and spends little time on the noise.
//
// To serve a real robot: declare its channels in Spec(), read its sensors in
// Reset() and Act(), and send the command to its motors in Act(). Everything
// else (DDS, the step protocol, the command line) is the SDK's.
#include <iac/robot.h>

#include <cmath>
#include <memory>
#include <numbers>

namespace {

// The zone of motor command m: 0 noise, 1 linear, 2 sine (the observer's
// label; the learner never sees it).
int ZoneOf(float m) { return m < -1.0f / 3 ? 0 : (m < 1.0f / 3 ? 1 : 2); }

// What the sensor reads after command m outside the noise zone.
float Response(float m) {
  if (ZoneOf(m) == 1) return static_cast<float>(3.0 * m);
  return static_cast<float>(0.8 * std::sin(6.0 * std::numbers::pi * m));
}

iac::WorldSpec Spec() {
  iac::WorldSpec spec;
  spec.name = "line-robot";
  spec.motors = {{"m", -1.0, 1.0}};
  spec.sensors = {{"s", -1.0, 1.0}};
  spec.Validate();
  return spec;
}

class LineRobot final : public iac::World {
 public:
  const iac::WorldSpec& spec() const override { return spec_; }

  // Homes the robot: the sensor reads 0. The seed makes the noise
  // reproducible, so that a run can be repeated exactly.
  void Reset(std::uint64_t seed) override {
    rng_ = iac::Rng(seed);
    s_[0] = 0.0f;
  }

  std::span<const float> sensors() const override { return s_; }

  // Executes m and measures S(t+1). Out-of-range commands are refused
  // (std::invalid_argument) before they reach a motor.
  void Act(std::span<const float> m) override {
    spec_.CheckAction(m);
    s_[0] = ZoneOf(m[0]) == 0 ? static_cast<float>(rng_.Uniform(-1.0, 1.0)) : Response(m[0]);
  }

  std::vector<std::string> LabelNames() const override { return {"zone"}; }
  void Label(std::span<const float> m, std::span<const float>, std::span<int> out) const override {
    out[0] = ZoneOf(m[0]);
  }

 private:
  iac::WorldSpec spec_ = Spec();
  iac::Rng rng_;
  float s_[1] = {0.0f};
};

}  // namespace

int main(int argc, char** argv) {
  return iac::robot::ServeRobot(
      argc, argv,
      "my-robot: a one-dimensional toy robot served to an IAC stack (docs/robots.md).\n"
      "Start the stack with 'deploy/iac-stack up --robot external', then this program with the\n"
      "flags the launcher prints (--domain, --run-id, --config, --stack, --dds-config).",
      [](const iac::Experiment&) { return std::make_unique<LineRobot>(); });
}
