// The guard in front of toml++: what a robot file's bytes must be before the
// library sees them.
//
// Debian 12 ships toml++ 3.3.0, whose parser states what it expects with
// TOML_ASSERT_ASSUME and TOML_UNREACHABLE. With assertions on they abort; with
// assertions off (every Release build) they become __builtin_assume(false) and
// __builtin_unreachable(): undefined behaviour. Fuzzing the robot file parser
// with assertions on (tests/fuzz/robot_toml/, `make fuzz`) reaches three of
// them from a few bytes, each a class of input:
//   1. any non-ASCII character (U+00A1 and up, e.g. an "é" in a comment):
//      is_non_ascii_horizontal_whitespace() reaches TOML_UNREACHABLE;
//   2. a table header that does not start with a key ("[=x]", "[.x]", "[\n",
//      "[[ =x]]"): parse_table_header() calls parse_key(), which assumes a
//      bare-key character or a quote;
//   3. a '}' where an array expects a value ("a = [}", "a = [1, }",
//      "a = {b = [}}"): parse_array() calls parse_value(), which assumes no
//      value terminator.
//   4. a date and time written with a space whose time is one digit and a
//      terminator ("1979-05-27 7 "): parse_value's scan assumes no terminator
//      after the digit. What toml++ takes for such a date is any ten
//      characters (not counting '_') that start with a digit and have '-'
//      fifth and eighth ("6668-b6--=" and "8\"[-------" too, found by fuzzing
//      the drives' set-up file, tests/fuzz/drive_setup/). The guard refuses
//      that word, a blank, a digit and a terminator anywhere, comments and
//      strings included: its own idea of where a string ends need not be
//      toml++'s, and the rule does not depend on it. It also refuses a quote
//      glued to a bare word ("1'"), which toml++ reads as part of the word
//      where a lexer would open a string.
// A robot file needs none of these, so the guard refuses them, and more than
// them where that keeps it simple: the text must be printable ASCII (tab, line
// feed and carriage return allowed), every table header line must start with
// a key, and no '{' or '}' may appear outside comments and strings (inline
// tables: a robot file writes [section] tables). And at most max_bytes.
#pragma once

#include <cstddef>
#include <string>

#include "core/status.hpp"

namespace robotenis::config {

/// kOk, or kMalformed / kInvalidArgument naming the file (`kind` '`name`'), the line and the reason.
Result<void> check_toml_bytes(const std::string& text, const std::string& name, std::size_t max_bytes,
                              const char* kind = "robot file");

}  // namespace robotenis::config
