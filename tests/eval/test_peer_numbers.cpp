// The peers' published numbers on real data, reproduced (shared/data/evo/SOURCE.txt and
// shared/data/kitti-odom-eval/SOURCE.txt). Tolerances are relative.
#include <gtest/gtest.h>

#include <cmath>

#include "agrivo/eval/evaluate.h"
#include "agrivo/eval/kitti_metric.h"
#include "agrivo/io/trajectory_io.h"
#include "test_paths.h"

namespace agrivo {
namespace {

constexpr double kRelTol = 1e-6;  // far tighter than the 0.1 % asked for

#define EXPECT_REL(actual, expected) \
  EXPECT_NEAR((actual), (expected), std::fabs(expected) * kRelTol) << #actual

LoadedTrajectory load(const std::filesystem::path& p) { return readTrajectory(p); }

struct EvoStats {
  double rmse, mean, median, std, min, max, sse;
};

// single_pair_tol: for the median and min, each one pair's error. evo computes RPE on the
// 3x4 matrices as read; the KITTI files hold R with 9 digits (diagonals like 0.999999940), and
// agrivo re-orthonormalises R, which moves a single 10 m pair's error by up to ~3e-7 m
// (checked: on the raw matrices the min and median agree with evo to 1e-12). The aggregates
// (rmse, mean, std, sse) average this out to < 1e-6.
void expectStats(const ErrorStatistics& s, const EvoStats& e, double single_pair_tol = kRelTol) {
  EXPECT_REL(s.rmse, e.rmse);
  EXPECT_REL(s.mean, e.mean);
  EXPECT_NEAR(s.median, e.median, e.median * single_pair_tol);
  EXPECT_REL(s.std, e.std);
  EXPECT_NEAR(s.min, e.min, e.min * single_pair_tol);
  EXPECT_REL(s.max, e.max);
  EXPECT_REL(s.sse, e.sse);
}

class EvoKitti00 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto dir = test::sharedData() / "evo";
    gt_ = new LoadedTrajectory(load(dir / "KITTI_00_gt.txt"));
    orb_ = new LoadedTrajectory(load(dir / "KITTI_00_ORB.txt"));
    sptam_ = new LoadedTrajectory(load(dir / "KITTI_00_SPTAM.txt"));
  }
  static void TearDownTestSuite() {
    delete gt_;
    delete orb_;
    delete sptam_;
  }
  // evo_ape kitti gt est -a: SE(3) Umeyama on the raw poses, APE translation part.
  static ApeResult ape(const LoadedTrajectory& est) {
    const auto a = estimateAlignment(est.trajectory, gt_->trajectory, AlignmentMethod::kSE3);
    EXPECT_TRUE(a.has_value());
    return computeApe(gt_->trajectory, applyAlignment(est.trajectory, *a));
  }
  // evo_rpe kitti gt est --delta 10 --delta_unit m: unaligned, consecutive pairs.
  static RpeResult rpe(const LoadedTrajectory& est) {
    RpeOptions o;
    o.delta = 10.0;
    o.unit = DeltaUnit::kMeters;
    return computeRpe(gt_->trajectory, est.trajectory, o);
  }
  static inline LoadedTrajectory* gt_ = nullptr;
  static inline LoadedTrajectory* orb_ = nullptr;
  static inline LoadedTrajectory* sptam_ = nullptr;
};

TEST_F(EvoKitti00, OrbApeSE3) {
  ASSERT_EQ(orb_->trajectory.size(), 4541u);
  expectStats(ape(*orb_).translation,
              {1.3034497145650266, 1.1569971285389768, 1.065624769555848, 0.6002822693968323,
               0.06931322021483087, 3.587949120678954, 7715.073440292808});
}

TEST_F(EvoKitti00, SptamApeSE3) {
  expectStats(ape(*sptam_).translation,
              {3.738487907582613, 3.4909766330848684, 3.6425846417432637, 1.3376748418045645,
               0.694787347406252, 7.7689774065713175, 63466.34122337722});
}

TEST_F(EvoKitti00, OrbRpeDelta10m) {
  expectStats(rpe(*orb_).translation,
              {0.22626134329310163, 0.16901737200653275, 0.13848432516645606, 0.1504238127053164,
               0.025322719660754993, 1.2722090778658726, 18.07155100048597},
              2e-5);
}

TEST_F(EvoKitti00, SptamRpeDelta10m) {
  expectStats(rpe(*sptam_).translation,
              {0.27607109043606004, 0.22284797909537604, 0.1783338691210611, 0.16295405851853487,
               0.01875232105572263, 1.2065944255781629, 27.05641267596711},
              2e-5);
}

TEST_F(EvoKitti00, EvaluateTrajectoriesGivesTheSameApe) {
  // Through the CLI's path: frame-id association, SE(3) alignment.
  EvaluationOptions o;
  o.associate_by_frame_id = true;
  o.alignment = AlignmentMethod::kSE3;
  o.rpe.delta = 10.0;
  o.rpe.unit = DeltaUnit::kMeters;
  const EvaluationResult r =
      evaluateTrajectories(gt_->trajectory, gt_->frame_ids, orb_->trajectory, orb_->frame_ids, o);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.num_pairs, 4541u);
  EXPECT_REL(r.ape.translation.rmse, 1.3034497145650266);
  EXPECT_REL(r.rpe.translation.rmse, 0.22626134329310163);
  ASSERT_TRUE(r.kitti.has_value());
}

struct KittiOdomEvalCase {
  const char* seq;
  double t_percent, r_deg_per_100m, ate_m, rpe_m, rpe_deg;
};

void checkKittiOdomEval(const KittiOdomEvalCase& c) {
  const auto root = test::sharedData() / "kitti-odom-eval";
  const LoadedTrajectory gt = load(root / "gt_poses" / (std::string(c.seq) + ".txt"));
  const LoadedTrajectory est = load(root / "result" / "example_0" / (std::string(c.seq) + ".txt"));
  ASSERT_EQ(est.format, TrajectoryFormat::kKittiIndexed);
  // On the matrices as read (the tool's arithmetic): every figure to 1e-9.
  const auto r =
      evaluateKittiOdometry(gt.matrices, est.matrices, est.frame_ids, AlignmentMethod::kSim3);
  ASSERT_TRUE(r.has_value());
  constexpr double kExact = 1e-9;
  EXPECT_NEAR(r->kitti.translation_percent, c.t_percent, c.t_percent * kExact);
  EXPECT_NEAR(r->kitti.rotation_deg_per_100m, c.r_deg_per_100m, c.r_deg_per_100m * kExact);
  EXPECT_NEAR(r->ate_rmse_m, c.ate_m, c.ate_m * kExact);
  EXPECT_NEAR(r->rpe_translation_mean_m, c.rpe_m, c.rpe_m * kExact);
  EXPECT_NEAR(r->rpe_rotation_mean_deg, c.rpe_deg, c.rpe_deg * kExact);
  EXPECT_EQ(r->num_frames, est.trajectory.size());

  // On agrivo's poses (R re-orthonormalised; the GT has 7 digits): the same up to the
  // rounding of the files. The small consecutive-frame rotations of the RPE angle are the
  // most sensitive (0.4 % on seq 09), the 100..800 m sub-sequences 3e-5 at most.
  const auto s =
      evaluateKittiOdometry(gt.trajectory, est.trajectory, est.frame_ids, AlignmentMethod::kSim3);
  ASSERT_TRUE(s.has_value());
  EXPECT_REL(s->kitti.translation_percent, c.t_percent);
  EXPECT_NEAR(s->kitti.rotation_deg_per_100m, c.r_deg_per_100m, c.r_deg_per_100m * 1e-4);
  EXPECT_REL(s->ate_rmse_m, c.ate_m);
  EXPECT_REL(s->rpe_translation_mean_m, c.rpe_m);
  EXPECT_NEAR(s->rpe_rotation_mean_deg, c.rpe_deg, c.rpe_deg * 1e-2);

  // Through evaluateTrajectories (what `agrivo eval --align sim3` prints).
  EvaluationOptions o;
  o.associate_by_frame_id = true;
  o.alignment = AlignmentMethod::kSim3;
  const EvaluationResult e =
      evaluateTrajectories(gt.trajectory, gt.frame_ids, est.trajectory, est.frame_ids, o);
  ASSERT_TRUE(e.ok) << e.failure;
  ASSERT_TRUE(e.kitti.has_value());
  EXPECT_REL(e.kitti->translation_percent, c.t_percent);
  EXPECT_REL(e.ape.translation.rmse, c.ate_m);
}

TEST(KittiOdomEval, Example0Seq09Sim3) {
  checkKittiOdomEval({"09", 2.884112511407129, 0.24905618674615418, 8.38661922878607,
                      0.34341307706920193, 0.0633886066529585});
}

TEST(KittiOdomEval, Example0Seq10Sim3) {
  checkKittiOdomEval({"10", 3.297839536933298, 0.3045899519453301, 6.630158107185018,
                      0.04735256371856307, 0.06626406473816236});
}

}  // namespace
}  // namespace agrivo
