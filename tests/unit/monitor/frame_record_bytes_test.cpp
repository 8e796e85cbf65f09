// A record whose reason and faults quote bytes of a corrupt input file (not UTF-8) is still
// written as one valid JSON line, the bytes replaced by U+FFFD (found by fuzzing, issue 9: the
// JSON writer threw, which ended a monitor run).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "sepmon/monitor/frame_record.hpp"

namespace sepmon::monitor {
namespace {

TEST(FrameRecordBytesTest, InvalidUtf8InTheFaultsIsReplacedNotThrown) {
  FrameRecord r;
  r.frame = 34;
  r.verdict = Verdict::kUnknown;
  r.reason = "f.json: frame 34: not valid JSON: last read: '\xbc\xff'";
  r.faults = {r.reason};
  std::string line;
  ASSERT_NO_THROW(line = toJsonLine(r));
  const nlohmann::json j = nlohmann::json::parse(line);  // valid UTF-8 JSON again
  const std::string reason = j["reason"].get<std::string>();
  EXPECT_NE(reason.find("last read: '\xef\xbf\xbd\xef\xbf\xbd'"), std::string::npos) << reason;
  EXPECT_EQ(frameRecordFromJson(line, "t.jsonl", 1).frame, 34);
}

}  // namespace
}  // namespace sepmon::monitor
