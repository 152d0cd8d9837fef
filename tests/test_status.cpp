// The error vocabulary: a failure propagates through ROBOTENIS_TRY and
// ROBOTENIS_ASSIGN_OR_RETURN unchanged, whatever the enclosing function
// returns; context lines nest outermost first and are cut, never overrun;
// the formatted line carries every part of the error.
#include <cstring>
#include <memory>
#include <string>

#include "core/status.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Error;
using robotenis::format_error;
using robotenis::kErrorContextSize;
using robotenis::make_error;
using robotenis::Result;
using robotenis::Status;
using robotenis::with_context;

namespace {

Result<int> half(int v) {
  if (v % 2 != 0) return Error{Status::kInvalidArgument, 2, "odd value", static_cast<double>(v), 0.0, 7};
  return v / 2;
}

Result<int> quarter(int v) {
  int h = 0;
  ROBOTENIS_ASSIGN_OR_RETURN(h, half(v));
  ROBOTENIS_ASSIGN_OR_RETURN(const int q, half(h));
  return q;
}

Result<void> check_quarter(int v) {
  ROBOTENIS_TRY(quarter(v));
  return {};
}

Status status_of_quarter(int v) {
  ROBOTENIS_TRY(quarter(v));
  return Status::kOk;
}

Result<void> from_status(Status s) {
  ROBOTENIS_TRY(s);
  return {};
}

Result<std::unique_ptr<int>> boxed(int v) {
  if (v < 0) return make_error(Status::kInvalidArgument, "negative: %d", v);
  return std::make_unique<int>(v);
}

std::string line(const Error& e, const char* index_name = "segment") {
  char buf[256];
  return format_error(e, index_name, buf, sizeof buf);
}

}  // namespace

TEST_GROUP(ErrorVocabulary){};

TEST(ErrorVocabulary, AssignOrReturnYieldsTheValue) {
  const Result<int> r = quarter(12);
  CHECK(r.ok());
  LONGS_EQUAL(3, *r);
}

TEST(ErrorVocabulary, FailurePropagatesUnchangedThroughEveryLevel) {
  // 6 / 2 = 3, odd: the inner call fails on its second step.
  const Result<void> r = check_quarter(6);
  CHECK(!r.ok());
  CHECK(r.status() == Status::kInvalidArgument);
  LONGS_EQUAL(2, r.error().arm);
  LONGS_EQUAL(7, r.error().index);
  DOUBLES_EQUAL(3.0, r.error().value, 0.0);
  STRCMP_EQUAL("odd value", r.error().what);
  CHECK(status_of_quarter(6) == Status::kInvalidArgument);
  CHECK(status_of_quarter(8) == Status::kOk);
}

TEST(ErrorVocabulary, TryTakesABareStatus) {
  CHECK(from_status(Status::kOk).ok());
  CHECK(from_status(Status::kBusOff).status() == Status::kBusOff);
}

TEST(ErrorVocabulary, MoveOnlyValues) {
  Result<std::unique_ptr<int>> r = boxed(5);
  CHECK(r.ok());
  LONGS_EQUAL(5, **r);
  const Result<std::unique_ptr<int>> bad = boxed(-1);
  CHECK(!bad.ok());
  STRCMP_EQUAL("negative: -1", line(bad.error()).c_str());
}

TEST(ErrorVocabulary, FormattedLineHasEveryPart) {
  const Error e{Status::kJointLimit, 2, "alpha above the joint maximum [rad]", 1.62, 1.54, 3};
  STRCMP_EQUAL("joint limit: segment 3: arm 2: alpha above the joint maximum [rad] (value 1.62, limit 1.54)",
               line(e).c_str());
  STRCMP_EQUAL(
      "motion file 'm.csv': joint limit: waypoint 3: arm 2: alpha above the joint maximum [rad] "
      "(value 1.62, limit 1.54)",
      line(with_context(e, "motion file '%s'", "m.csv"), "waypoint").c_str());
}

TEST(ErrorVocabulary, ContextNestsOutermostFirst) {
  const Error inner = make_error(Status::kInvalidArgument, "'abc' is not a finite number");
  const Error outer = with_context(with_context(inner, "line %d", 4), "motion file '%s'", "m.csv");
  STRCMP_EQUAL("motion file 'm.csv': line 4: 'abc' is not a finite number", line(outer).c_str());
}

TEST(ErrorVocabulary, LongContextIsCutNotOverrun) {
  const std::string long_name(400, 'x');
  const Error e = with_context(make_error(Status::kIoError, "%s", long_name.c_str()), "%s", long_name.c_str());
  LONGS_EQUAL(kErrorContextSize - 1, std::strlen(e.context.data()));
  char small[16];
  format_error(e, "line", small, sizeof small);
  LONGS_EQUAL(sizeof small - 1, std::strlen(small));
}
