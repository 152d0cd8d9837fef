// The drives' set-up as data: the checks of one write (drivers/canopen/drive_setup.hpp)
// and the file that holds them (config/drive_setup_file.hpp).
#include <string>

#include "config/drive_setup_file.hpp"
#include "drivers/canopen/drive_setup.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using namespace robotenis::canopen;

namespace {

#define STATUS_EQUAL(expected, actual) LONGS_EQUAL(static_cast<int>(expected), static_cast<int>(actual))

std::string context(const Error& e) { return std::string(e.context.data()); }

Result<DriveSetup> parse(const std::string& text) { return config::parse_drive_setup_text(text, "drives.toml"); }

}  // namespace

TEST_GROUP(DriveSetupWrite){};

TEST(DriveSetupWrite, ValuesTravelAsTwosComplementInTheirTypesBytes) {
  // CiA 301 basic types, little-endian on the wire: INTEGER16 -2 is 0xFFFE, INTEGER8 -128 is 0x80.
  LONGS_EQUAL(0xFFFE, wire_value({0x2000, 0, SdoType::kI16, -2, true}));
  LONGS_EQUAL(0x80, wire_value({0x2000, 0, SdoType::kI8, -128, true}));
  UNSIGNED_LONGS_EQUAL(0x80000000U, wire_value({0x2000, 0, SdoType::kI32, -2147483648LL, true}));
  UNSIGNED_LONGS_EQUAL(0xFFFFFFFFU, wire_value({0x2000, 0, SdoType::kU32, 4294967295LL, true}));
  LONGS_EQUAL(1, size_of(SdoType::kU8));
  LONGS_EQUAL(2, size_of(SdoType::kI16));
  LONGS_EQUAL(4, size_of(SdoType::kI32));
}

TEST(DriveSetupWrite, AValueOutsideItsTypeIsRefused) {
  CHECK(check_setup_write({0x6085, 0, SdoType::kU8, 255, true}).ok());
  const Result<void> u8 = check_setup_write({0x6085, 0, SdoType::kU8, 256, true});
  STATUS_EQUAL(Status::kInvalidArgument, u8.status());
  STRCMP_CONTAINS("value 256 does not fit u8", context(u8.error()).c_str());
  CHECK_FALSE(check_setup_write({0x6085, 0, SdoType::kU32, -1, true}).ok());
  CHECK_FALSE(check_setup_write({0x6085, 0, SdoType::kI16, -32769, true}).ok());
  CHECK(check_setup_write({0x6085, 0, SdoType::kI16, -32768, true}).ok());
  CHECK_FALSE(check_setup_write({0x6085, 0, SdoType::kU32, 4294967296LL, true}).ok());
}

TEST(DriveSetupWrite, TheObjectsTheMasterOwnsAreRefusedWithTheirReason) {
  struct Case {
    std::uint16_t index;
    const char* says;
  };
  const Case cases[] = {
      {0x1017, "heartbeat"},         {0x1400, "RPDO's communication"}, {0x15FF, "RPDO's communication"},
      {0x1600, "RPDO's mapping"},    {0x1A00, "TPDO's mapping"},       {0x6040, "controlword"},
      {0x6060, "mode of operation"}, {0x60C2, "interpolation period"}, {0x60FF, "target velocity"}};
  for (const Case& c : cases) {
    const Result<void> r = check_setup_write({c.index, 0, SdoType::kU32, 0, true});
    STATUS_EQUAL(Status::kInvalidArgument, r.status());
    STRCMP_CONTAINS(c.says, context(r.error()).c_str());
  }
  // Next to them, objects a drive brand sets are allowed.
  CHECK(check_setup_write({0x1C00, 0, SdoType::kU8, 0, true}).ok());
  CHECK(check_setup_write({0x6072, 0, SdoType::kU16, 1000, true}).ok());
  CHECK(check_setup_write({0x60C5, 0, SdoType::kU32, 1, true}).ok());
}

TEST_GROUP(DriveSetupFile){};

TEST(DriveSetupFile, ReadsEveryWriteInOrder) {
  const Result<DriveSetup> s = parse(
      "# a lab's drives\n"
      "[[write]]\nname = \"quick stop deceleration\"\nindex = 0x6085\ntype = \"u32\"\nvalue = 200000\n"
      "[[write]]\nindex = 0x2010\nsubindex = 2\ntype = \"i16\"\nvalue = -300\nreadback = false\n");
  CHECK_TRUE(s.ok());
  LONGS_EQUAL(2, s->count);
  LONGS_EQUAL(0x6085, s->writes[0].index);
  LONGS_EQUAL(0, s->writes[0].subindex);
  CHECK(s->writes[0].type == SdoType::kU32);
  LONGS_EQUAL(200000, s->writes[0].value);
  CHECK_TRUE(s->writes[0].readback);
  LONGS_EQUAL(0x2010, s->writes[1].index);
  LONGS_EQUAL(2, s->writes[1].subindex);
  CHECK(s->writes[1].type == SdoType::kI16);
  LONGS_EQUAL(-300, s->writes[1].value);
  CHECK_FALSE(s->writes[1].readback);
}

TEST(DriveSetupFile, AFileWithoutWritesIsTheMastersSetUpAlone) {
  const Result<DriveSetup> s = parse("# nothing beyond the master's own set-up\n");
  CHECK_TRUE(s.ok());
  LONGS_EQUAL(0, s->count);
}

TEST(DriveSetupFile, EveryMistakeNamesTheWriteAndTheKey) {
  struct Case {
    const char* text;
    const char* says;
  };
  const Case cases[] = {
      {"[[write]]\nindex = 0x6085\ntype = \"u32\"\nvalue = 1\nspeed = 3\n", "write 1: unknown key 'speed'"},
      {"[[write]]\nindex = 0x6085\nvalue = 1\n", "write 1: missing key 'type'"},
      {"[[write]]\nindex = 0x6085\ntype = \"u24\"\nvalue = 1\n", "type: 'u24' is not one of"},
      {"[[write]]\nindex = 0x6085\ntype = \"u32\"\n", "missing key 'value'"},
      {"[[write]]\nindex = 0x6085\ntype = \"u32\"\nvalue = 1.5\n", "value: expected a whole number"},
      {"[[write]]\nindex = 0x6085\ntype = \"u8\"\nvalue = 300\n", "value 300 does not fit u8"},
      {"[[write]]\nindex = 0x10000\ntype = \"u8\"\nvalue = 1\n", "index: not an object index"},
      {"[[write]]\nindex = 0x6085\nsubindex = 256\ntype = \"u8\"\nvalue = 1\n", "subindex: not 0..255"},
      {"[[write]]\nindex = 0x6085\ntype = \"u8\"\nvalue = 1\nreadback = 1\n", "readback: expected true or false"},
      {"[[write]]\nname = \"ok\"\nindex = 0x6085\ntype = \"u8\"\nvalue = 1\n"
       "[[write]]\nname = \"mode\"\nindex = 0x6060\ntype = \"i8\"\nvalue = 3\n",
       "write 2 (mode): 0x6060 is the mode of operation"},
      {"[drives]\nx = 1\n", "unknown key 'drives'"},
      {"write = 3\n", "'write' must be [[write]] tables"},
      {"[[write]\n", "line 1"},
  };
  for (const Case& c : cases) {
    const Result<DriveSetup> s = parse(c.text);
    CHECK_FALSE_TEXT(s.ok(), c.text);
    STRCMP_CONTAINS(c.says, context(s.error()).c_str());
    STRCMP_CONTAINS("drives.toml", context(s.error()).c_str());
  }
}

TEST(DriveSetupFile, MoreWritesThanTheMasterHoldsAreRefused) {
  std::string text;
  for (std::size_t i = 0; i <= kMaxSetupWrites; ++i) text += "[[write]]\nindex = 0x2000\ntype = \"u8\"\nvalue = 1\n";
  const Result<DriveSetup> s = parse(text);
  STATUS_EQUAL(Status::kCapacityExceeded, s.status());
  STRCMP_CONTAINS("17 writes, at most 16", context(s.error()).c_str());
}
