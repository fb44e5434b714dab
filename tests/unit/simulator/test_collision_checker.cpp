#include "trustfly/simulator/collision_checker.hpp"
#include "trustfly/simulator/forest_generator.hpp"
#include "trustfly/common/prng.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace trustfly::simulator {
namespace {

TEST(SimCollisionChecker, PointCylinderDistanceAnalyticCases) {
  const Tree t{0.0, 0.0, 0.5, 3.0};
  EXPECT_NEAR(pointCylinderDistance({2.0, 0.0, 1.0}, t), 1.5, 1e-12);   // beside
  EXPECT_NEAR(pointCylinderDistance({0.0, 0.0, 4.0}, t), 1.0, 1e-12);   // above the cap
  EXPECT_NEAR(pointCylinderDistance({3.5, 0.0, 7.0}, t), 5.0, 1e-12);   // off the rim (3-4-5)
  EXPECT_NEAR(pointCylinderDistance({0.2, 0.0, 1.0}, t), -0.3, 1e-12);  // inside
}

TEST(SimCollisionChecker, FclAgreesWithAnalyticDistanceOnThousandsOfRandomPoses) {
  // GIVEN the dense forest and a 0.18 m body sphere
  const ForestWorld w = generateForest(ForestDensity::kDense, 11);
  const double body = 0.18;
  CollisionChecker checker(w, body);
  Prng rng(99);
  int contacts = 0, free = 0;
  for (int k = 0; k < 5000; ++k) {
    // WHEN the body is placed near a random tree (so both outcomes are frequent), sometimes
    // above its top
    const Tree& near = w.trees[static_cast<size_t>(rng.next() % w.trees.size())];
    const Eigen::Vector3d p(near.x_m + rng.uniform(-0.8, 0.8), near.y_m + rng.uniform(-0.8, 0.8),
                            rng.uniform(0.3, 6.5));
    double analytic = std::numeric_limits<double>::infinity();
    int nearest = -1;
    for (size_t i = 0; i < w.trees.size(); ++i) {
      const double d = pointCylinderDistance(p, w.trees[i]) - body;
      if (d < analytic) {
        analytic = d;
        nearest = static_cast<int>(i);
      }
    }
    if (std::abs(analytic) < 1e-6) continue;  // on the boundary either answer is right
    // THEN FCL's broad + narrow phase says "contact" exactly when the analytic distance < 0
    const int contact = checker.firstContact(p);
    EXPECT_EQ(contact >= 0, analytic < 0.0) << p.transpose() << " d=" << analytic;
    if (analytic < 0.0) {
      ++contacts;
      EXPECT_EQ(checker.clearance(p), 0.0);
      EXPECT_LT(pointCylinderDistance(p, w.trees[static_cast<size_t>(contact)]) - body, 0.0);
    } else {
      ++free;
      // AND the clearance query returns the analytic distance and the nearest tree
      int index = -2;
      EXPECT_NEAR(checker.clearance(p, &index), analytic, 1e-9) << p.transpose();
      EXPECT_EQ(index, nearest);
    }
  }
  EXPECT_GT(contacts, 500);
  EXPECT_GT(free, 500);
}

TEST(SimCollisionChecker, EmptyWorldAndGround) {
  ForestWorld w;
  CollisionChecker checker(w, 0.2);
  EXPECT_EQ(checker.firstContact({1.0, 0.0, 1.0}), -1);
  EXPECT_TRUE(std::isinf(checker.clearance({1.0, 0.0, 1.0})));
  EXPECT_TRUE(checker.touchesGround({1.0, 0.0, 0.15}));
  EXPECT_FALSE(checker.touchesGround({1.0, 0.0, 0.25}));
  // A non-finite pose is no contact, not a crash.
  EXPECT_EQ(checker.firstContact({std::nan(""), 0.0, 1.0}), -1);
}

}  // namespace
}  // namespace trustfly::simulator
