add_library(iac_core params.cc spec.cc rng.cc split.cc partition.cc progress.cc expert.cc policy.cc
            learner.cc step.cc decider.cc resume.cc step_assembler.cc free_running.cc run_start.cc shard.cc
            shard_members.cc ownership.cc learner_snapshot.cc shard_snapshot.cc)
target_link_libraries(iac_core PUBLIC Eigen3::Eigen PRIVATE iac_warnings)
