// ASF/AMC reading and the baked BVH: a two-bone skeleton whose bone frames are turned by `axis`, with
// positions and rotations worked out by hand; the dof order; real HDM05 files; broken input.
#include "freetalker/io/asf_amc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "freetalker/base/error.h"
#include "freetalker/motion/kinematics.h"
#include "test_support.h"

namespace {

constexpr double kUnit = 0.0254 / 0.45;  // metres per file unit at `length 0.45`

// upper: 4.5 units along +X from the root; lower: 9 units further along +X. Both bone frames are
// turned 90° about Z by `axis`, so each bone's local X is world +Y.
const char* kAsf = R"(# hand-made
:version 1.10
:name Tiny
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
   anything at all
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name upper
     direction 1 0 0
     length 4.5
     axis 0 0 90  XYZ
    dof rx ry rz
    limits (-180.0 180.0)
           (-180.0 180.0)
           (-180.0 180.0)
  end
  begin
     id 2
     name lower
     direction 1 0 0
     length 9
     axis 0 0 90 XYZ
    dof rx
    limits (-10.0 170.0)
  end
  begin
     id 3
     name side
     direction 0 0 1
     length 1
     axis 0 0 0 XYZ
    dof rx rz
  end
:hierarchy
  begin
    root upper side
    upper lower
  end
)";

// Frame 1: rest. Frame 2: lower turns 90° about its local X (world +Y). Frame 3: the root moves 4.5
// units along +X and turns 90° about +Y; side's dof rx rz = (90, 90).
const char* kAmc = R"(#!OML:ASF tiny.asf
:FULLY-SPECIFIED
:DEGREES
1
root 0 0 0 0 0 0
upper 0 0 0
lower 0
side 0 0
2
root 0 0 0 0 0 0
upper 0 0 0
lower 90
side 0 0
3
root 4.5 0 0 0 90 0
upper 0 0 0
lower 0
side 90 90
)";

TEST(AsfSkeleton, ReadsUnitsRootBonesAndHierarchy) {
  const ft::AsfSkeleton asf = ft::parse_asf(kAsf, "tiny.asf");
  EXPECT_EQ(asf.name, "Tiny");
  EXPECT_DOUBLE_EQ(asf.length, 0.45);
  EXPECT_DOUBLE_EQ(asf.metres_per_unit(), kUnit);
  EXPECT_EQ(asf.root_order, (std::vector<std::string>{"TX", "TY", "TZ", "RX", "RY", "RZ"}));
  ASSERT_EQ(asf.bones.size(), 3u);
  EXPECT_EQ(asf.bones[1].name, "lower");
  EXPECT_EQ(asf.bones[1].parent, 0);
  EXPECT_EQ(asf.bones[0].parent, -1);
  EXPECT_EQ(asf.bones[0].dof, (std::vector<std::string>{"rx", "ry", "rz"}));
  EXPECT_EQ(asf.bones[1].axis, ft::Vec3(0, 0, 90));
}

TEST(AsfAmcBvh, OffsetsAreParentBonesAndRotationsAreConjugatedByTheAxisFrame) {
  const ft::AsfSkeleton asf = ft::parse_asf(kAsf, "tiny.asf");
  const ft::AmcMotion amc = ft::parse_amc(kAmc, "tiny.amc", asf);
  ASSERT_EQ(amc.num_frames(), 3);
  EXPECT_EQ(amc.frame_numbers, (std::vector<int>{1, 2, 3}));
  const ft::BvhFile bvh = ft::asf_amc_bvh(asf, amc, 120);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 1.0 / 120);
  ASSERT_EQ(bvh.joints.size(), 4u);  // root, upper, lower, side (depth first)
  const int upper = bvh.index_of("upper"), lower = bvh.index_of("lower"), side = bvh.index_of("side");
  EXPECT_EQ(bvh.joints[lower].parent, upper);
  // A bone starts where its parent ends: lower's offset is upper's direction · length, in metres.
  EXPECT_NEAR((bvh.joints[upper].offset - ft::Vec3::Zero()).norm(), 0, 1e-12);
  EXPECT_NEAR((bvh.joints[lower].offset - ft::Vec3(4.5 * kUnit, 0, 0)).norm(), 0, 1e-12);
  EXPECT_TRUE(bvh.joints[lower].has_end_site);
  EXPECT_NEAR((bvh.joints[lower].end_site - ft::Vec3(9 * kUnit, 0, 0)).norm(), 0, 1e-12);

  // Frame 2: rx 90° in lower's frame (local X = world +Y) is C·Rx·C⁻¹ = 90° about world +Y, which
  // turns the bone (+X) to −Z.
  EXPECT_NEAR((bvh.local_rotation(1, lower) * ft::Vec3::UnitX() - ft::Vec3(0, 0, -1)).norm(), 0, 1e-9);
  // Frame 3: the root at 4.5 units along +X, turned 90° about +Y: upper's end (lower's start) lies
  // 4.5 units behind it.
  const ft::Matrix world = ft::bvh_world_positions(bvh);
  EXPECT_NEAR((ft::joint_at(world, 2, 0) - ft::Vec3(4.5 * kUnit, 0, 0)).norm(), 0, 1e-9);
  EXPECT_NEAR((ft::joint_at(world, 2, lower) - ft::Vec3(4.5 * kUnit, 0, -4.5 * kUnit)).norm(), 0, 1e-9);
  // dof rx rz applies X first, then Z (fixed axes): Rz(90°)·Rx(90°) sends +X to +Y (the other order
  // would send it to +Z).
  EXPECT_NEAR((bvh.local_rotation(2, side) * ft::Vec3::UnitX() - ft::Vec3::UnitY()).norm(), 0, 1e-9);
}

TEST(AsfAmcFiles, RealHdm05ActorStandsUpright) {
  const std::string asf_path = ft_test::shared_path("data/hdm05/asf/HDM_bd.asf");
  const std::string amc_path = ft_test::shared_path("data/hdm05/amc/HDM_bd_depositFloorR_001_120.amc");
  if (!std::filesystem::exists(asf_path) || !std::filesystem::exists(amc_path)) GTEST_SKIP() << "no HDM05 data";
  const ft::AsfSkeleton asf = ft::read_asf(asf_path);
  EXPECT_EQ(asf.bones.size(), 30u);
  const ft::AmcMotion amc = ft::read_amc(amc_path, asf);
  EXPECT_EQ(amc.num_frames(), 301);  // clips.tsv: 301 frames at 120 fps
  const ft::BvhFile bvh = ft::asf_amc_bvh(asf, amc, 120);
  const ft::Matrix world = ft::bvh_world_positions(bvh);
  const auto at = [&](const char* joint) { return ft::joint_at(world, 0, bvh.index_of(joint)); };
  EXPECT_GT(at("head").y() - at("ltoes").y(), 1.3);
  EXPECT_LT(at("ltoes").y(), 0.1);
  EXPECT_LT(at("lhand").y(), at("head").y());
  EXPECT_LT(at("rhand").y(), at("head").y());
}

TEST(AsfAmcErrors, NameTheFileLineAndField) {
  using ft_test::expect_error;
  const ft::AsfSkeleton asf = ft::parse_asf(kAsf, "tiny.asf");
  expect_error([&] { ft::parse_amc("1\nroot 0 0 0 0 0 0\nupper 0 0\n", "bad.amc", asf); }, "bad.amc:3: 'upper' has 2 values, its dof needs 3");
  expect_error([&] { ft::parse_amc("1\nroot 0 0 0 0 0 0\nelbow 0\n", "bad.amc", asf); }, "bad.amc:3: 'elbow' is not a bone");
  expect_error([&] { ft::parse_amc("1\nroot 0 0 0 0 0 0\nupper 0 0 0\nlower 0\n2\n", "bad.amc", asf); }, "frame 1 lacks 'side'");
  expect_error([&] { ft::parse_amc("1\nroot 0 0 0 0 0 0\nupper 0 x 0\n", "bad.amc", asf); }, "bad.amc:3: 'upper': expected a number, got 'x'");
  expect_error([] { ft::parse_asf(":bonedata\n begin\n name a\n dof l\n end\n", "bad.asf"); }, "bad.asf:4: dof 'l'");
  expect_error([] { ft::parse_asf(":bonedata\n begin\n name a\n end\n", "bad.asf"); }, "bone 'a' is not in :hierarchy");
  expect_error([] { ft::parse_asf(":skin x\n", "bad.asf"); }, "bad.asf:1: ':skin' is not an ASF section");
  expect_error([] { ft::parse_asf(":bonedata\n begin\n name a\n axis 0 0 0 XXY\n end\n", "bad.asf"); }, "bad.asf:4: axis");
}

// Hostile input that native/fuzz/fuzz_asf_amc.cc is there to catch (issue 21): each of these once
// ended in something other than an ft::Error.

// std::stoi threw std::out_of_range for a frame number past INT_MAX.
TEST(AsfAmcHostile, AFrameNumberBeyondAnIntIsAnError) {
  const ft::AsfSkeleton asf = ft::parse_asf(kAsf, "tiny.asf");
  ft_test::expect_error([&] { ft::parse_amc("99999999999\nroot 0 0 0 0 0 0\n", "big.amc", asf); },
                        "big.amc:1: frame number '99999999999' is too large");
  const std::string frame = "\nroot 0 0 0 0 0 0\nupper 0 0 0\nlower 0\nside 0 0\n";
  EXPECT_EQ(ft::parse_amc("0000000000007" + frame, "zeros.amc", asf).frame_numbers, std::vector<int>{7});
}

// `id 2.52222e+55` (the fuzzer's input) was cast to int: undefined behaviour.
TEST(AsfAmcHostile, ABoneIdMustBeAnIntegerInRange) {
  const std::string rest = "\n name a\n end\n:hierarchy\n begin\n root a\n end\n";
  ft_test::expect_error([&] { ft::parse_asf(":bonedata\n begin\n id 2.52222e+55" + rest, "id.asf"); },
                        "id.asf:3: 'id': expected an integer, got '2.52222e+55'");
  ft_test::expect_error([&] { ft::parse_asf(":bonedata\n begin\n id 1.5" + rest, "id.asf"); }, "expected an integer");
  EXPECT_EQ(ft::parse_asf(":bonedata\n begin\n id 12" + rest, "id.asf").bones[0].id, 12);
}

// A chain of 200,000 bones: the depth-first walk recursed once per bone and overflowed the call stack,
// and each hierarchy name was found by a linear search (4·10^10 comparisons).
TEST(AsfAmcHostile, AHierarchyAsDeepAsTheFileIsLongIsRead) {
  constexpr int kBones = 200000;
  std::string asf_text = ":bonedata\n", hierarchy = ":hierarchy\nbegin\nroot b0\n";
  for (int b = 0; b < kBones; ++b) {
    asf_text += "begin\nname b" + std::to_string(b) + "\ndirection 0 1 0\nlength 0.001\nend\n";
    if (b > 0) hierarchy += "b" + std::to_string(b - 1) + " b" + std::to_string(b) + "\n";
  }
  const ft::AsfSkeleton asf = ft::parse_asf(asf_text + hierarchy + "end\n", "chain.asf");
  const ft::BvhFile bvh = ft::asf_amc_bvh(asf, ft::parse_amc("1\nroot 0 0 0 0 0 0\n", "chain.amc", asf));
  ASSERT_EQ(bvh.joints.size(), static_cast<std::size_t>(kBones) + 1);
  EXPECT_EQ(bvh.joints.back().name, "b" + std::to_string(kBones - 1));
  EXPECT_EQ(bvh.joints.back().parent, kBones - 1);
}

}  // namespace
