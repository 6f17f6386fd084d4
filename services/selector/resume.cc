// The selector's start: at S(0), or (started again after it died) at S(k),
// the step the world waits for; iac::RunStart decides when.
#include <spdlog/spdlog.h>

#include <stdexcept>

#include "services/selector/selector.h"

namespace iac::svc {

void Selector::TryStart() {
  if (!spec_) return;  // the early samples wait for it
  std::string waiting;
  std::vector<Refusal> refused;
  std::optional<StartPoint> p = start_.TryStart(*spec_, mode_ == Mode::kLockstep, waiting, refused);
  RefuseAll(refused);
  if (!p) {
    const auto now = std::chrono::steady_clock::now();
    if (!waiting.empty() && now - last_wait_log_ >= std::chrono::seconds(2)) {
      last_wait_log_ = now;
      spdlog::info("{}", waiting);
    }
    return;
  }
  const std::uint64_t k = p->start.step;
  if (p->resume) {
    decider_->Resume(*p->resume);  // throws for a policy that cannot resume
    spdlog::info("resuming the run at step {}: {} splits, generator at draw {}", k,
                 p->resume->splits.size(), p->resume->policy_draws);
  }
  started_ = true;
  resumed_at_ = k;
  if (mode_ == Mode::kFree) free_ = std::make_unique<FreeRunning>(*decider_, k);
  results_ = free_ ? static_cast<StepResults*>(free_.get()) : &assembler_;
  set_step(k);
  sensors_.Start(k, std::move(p->start.values));
  ReplayEarly();
}

void Selector::ReplayEarly() {
  // Lockstep: what is left is refused (a fresh start: nothing is in flight),
  // or was used by the resume. Free-running: the results are applied as
  // results of steps already decided.
  RunHistory& h = start_.history();
  auto replay = [&](dds::TopicId topic, std::uint64_t step, auto&& apply) {
    try {
      if (!Historical(step)) apply();
    } catch (const std::invalid_argument& e) {
      Refuse(topic, step, e.what());
    }
  };
  for (const SplitEvent& s : h.splits) {
    replay(dds::TopicId::kRegionSplit, s.step, [&] { OnSplit(s); });
  }
  for (const auto& [id, r] : h.progress) {
    replay(dds::TopicId::kLearningProgress, r.step, [&] { results_->AddProgress(id, r); });
  }
  for (auto& [id, r] : h.stats) {
    replay(dds::TopicId::kRegionStats, r.step, [&] { OnStats(id, std::move(r)); });
  }
  h = RunHistory{};
}

}  // namespace iac::svc
