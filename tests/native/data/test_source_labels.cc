// Captions from SmartBody and HDM05 clip names, and the labels.json sidecar: the hand named in the
// caption, names whose "Rt" is not a hand, the motion correcting a wrong hand, every real name phrased.
#include "freetalker/data/source_labels.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.h"

namespace {

namespace fs = std::filesystem;

TEST(SourceLabels, SmartBodyCaptionsNameTheHand) {
  const ft::SourceLabel a = ft::smartbody_label("ChrBrad@Idle01_IndicateLeftLf01");
  EXPECT_EQ(a.gesture, "IndicateLeft");
  EXPECT_EQ(a.hand, "left");
  EXPECT_EQ(a.caption, "a person points to the left with the left hand");
  EXPECT_TRUE(a.known);
  EXPECT_EQ(ft::smartbody_label("ChrBrad@Idle01_ChopBoth01").caption, "a person makes a chopping gesture with both hands");
  EXPECT_EQ(ft::smartbody_label("ChrGarza@IdleStand01_StopLeftRt01").caption, "a person raises the right hand to the left to say stop");
  EXPECT_EQ(ft::smartbody_label("ChrGarza@IdleStand01_NegateRightMidBt01").caption,
            "a person waves both hands to the right at chest height in a negating gesture");
  // "Rt" of a turn is its direction: no hand.
  const ft::SourceLabel turn = ft::smartbody_label("ChrBrad@Idle01_ToWalk01_Turn180Rt01");
  EXPECT_EQ(turn.hand, "");
  EXPECT_EQ(turn.caption, "a person turns around to the right and starts walking");
  // The base pose alone, and PNGestures' names (no hand in them; "intense" becomes an adverb).
  EXPECT_EQ(ft::smartbody_label("ChrBrad@Idle03").caption, "a person stands idle");
  EXPECT_EQ(ft::smartbody_label("pointleft_intense2").caption, "a person emphatically points to the left");
  EXPECT_EQ(ft::smartbody_label("stop2").caption, "a person raises their hands to say stop");
}

TEST(SourceLabels, TheMovingHandFillsInOrCorrectsTheName) {
  const ft::SourceLabel wrong = ft::smartbody_label("ChrBrad@Idle01_ReceiveLf01", "right");
  EXPECT_TRUE(wrong.hand_corrected);
  EXPECT_EQ(wrong.raw, "ChrBrad@Idle01_ReceiveLf01");
  EXPECT_EQ(wrong.caption, "a person draws the right hand in as if receiving something");
  const ft::SourceLabel none = ft::smartbody_label("pointleft2", "right");
  EXPECT_TRUE(none.hand_from_motion);
  EXPECT_EQ(none.caption, "a person points to the left with the right hand");
  // A name saying both hands, or one hand that does move, stays as named.
  EXPECT_EQ(ft::smartbody_label("ChrBrad@Idle01_StopBt01", "left").hand, "both");
  EXPECT_FALSE(ft::smartbody_label("ChrBrad@Idle01_YouLf01", "left").hand_corrected);
}

TEST(SourceLabels, UnknownNamesFallBackToTheirWords) {
  const ft::SourceLabel s = ft::smartbody_label("ChrBrad@Idle01_WaveHelloLf02");
  EXPECT_FALSE(s.known);
  EXPECT_EQ(s.caption, "a person makes a wave hello gesture with the left hand");
  const ft::SourceLabel h = ft::hdm05_label("HDM_bd_cartwheelLHandStart1Reps_001_120");
  EXPECT_FALSE(h.known);
  EXPECT_EQ(h.raw, "cartwheelLHandStart1Reps");
  EXPECT_EQ(h.caption, "a person does the motion 'cartwheel l hand start 1 reps'");
}

TEST(SourceLabels, Hdm05ClassesBecomePhrases) {
  const ft::SourceLabel squat = ft::hdm05_label("HDM_tr_squat1Reps_041_120");
  EXPECT_EQ(squat.raw, "squat1Reps");
  EXPECT_EQ(squat.caption, "a person does one squat");
  EXPECT_TRUE(squat.known);
  EXPECT_EQ(ft::hdm05_label("jumpingJack").caption, "a person does jumping jacks");
  EXPECT_EQ(ft::hdm05_label("HDM_bd_kickLFront1Reps_001_120").caption, "a person kicks forward once with the left leg");
}

// Every clip name in ../shared/data has a hand-written phrasing.
TEST(SourceLabels, EveryRealNameHasAPhrasing) {
  int smartbody = 0, hdm05 = 0;
  for (const char* folder : {"data/smartbody", "data/hdm05"}) {
    const fs::path root = ft_test::shared_path(folder);
    if (!fs::is_directory(root)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
      const fs::path& p = entry.path();
      if (p.extension() == ".skm") {
        ++smartbody;
        EXPECT_TRUE(ft::smartbody_label(p.stem().string()).known) << p;
      } else if (p.extension() == ".amc") {
        ++hdm05;
        EXPECT_TRUE(ft::hdm05_label(p.stem().string()).known) << p;
      }
    }
  }
  if (smartbody + hdm05 == 0) GTEST_SKIP() << "no SmartBody or HDM05 data";
  EXPECT_EQ(smartbody, 246);
  EXPECT_EQ(hdm05, 110);
}

TEST(SourceLabels, LabelsJsonMergesOnAppend) {
  const fs::path dir = ft_test::scratch_dir();
  ft::write_clip_labels(dir.string(), {{"a", "smartbody", "A@x", "a person shrugs", "a.skm"},
                                       {"b", "smartbody", "B@y", "a person shrugs", "b.skm"}}, false);
  ft::write_clip_labels(dir.string(), {{"b", "asf", "squat1Reps", "a person does one squat", "b.amc"}}, true);
  const nlohmann::json doc = nlohmann::json::parse(std::ifstream(dir / "labels.json"));
  EXPECT_EQ(doc["format"], "freetalker-clip-labels");
  ASSERT_EQ(doc["clips"].size(), 2u);
  EXPECT_EQ(doc["clips"][0]["id"], "a");
  EXPECT_EQ(doc["clips"][1]["action"], "squat1Reps");
  ft::write_clip_labels(dir.string(), {{"c", "asf", "x", "", "c.amc"}}, false);
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "labels.json"))["clips"].size(), 1u);
}

}  // namespace
