#include "config/toml_guard.hpp"

#include <cstdio>

#include "config/parse.hpp"

namespace robotenis::config {
namespace {

constexpr unsigned char kFirstPrintable = 0x20;
constexpr unsigned char kDelete = 0x7F;
constexpr std::size_t kDateLength = 10;  // "1979-05-27": what toml++ tries as a date before a blank

bool printable_ascii(unsigned char c) {
  return (c >= kFirstPrintable && c < kDelete) || c == '\t' || c == '\n' || c == '\r';
}

bool bare_key_or_quote(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '"' || c == '\'';
}

/// A line of code starting at `text[begin]` that is a table header, "[key]" or
/// "[[key]]", starts with a key (or is "[]", which toml++ reports itself).
bool header_starts_with_key(const std::string& text, std::size_t begin) {
  const auto skip_blanks = [&text](std::size_t k) {
    while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
    return k;
  };
  std::size_t i = skip_blanks(begin);
  if (i >= text.size() || text[i] != '[') return true;  // not a header
  i = skip_blanks(i + 1);
  if (i < text.size() && text[i] == '[') i = skip_blanks(i + 1);
  return i >= text.size() || text[i] == ']' || bare_key_or_quote(text[i]);
}

/// Where the scan is: in code, a comment, or one of TOML's four strings.
enum class Where { kCode, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral };

/// Walks the text as TOML's lexer does, far enough to tell code from comments
/// and strings; `reason` says what the first refused character broke.
class Scanner {
 public:
  explicit Scanner(const std::string& text) : text_(text) {}

  /// The 1-based line of the first refused character, 0 when there is none.
  std::size_t run(const char*& reason) {
    std::size_t line = 1;
    for (i_ = 0; i_ < text_.size(); ++i_) {
      const char c = text_[i_];
      if (!printable_ascii(static_cast<unsigned char>(c))) {
        reason = "a character that is not printable ASCII (a robot file is ASCII text)";
        return line;
      }
      if (where_ == Where::kCode && (i_ == 0 || text_[i_ - 1] == '\n') && !header_starts_with_key(text_, i_)) {
        reason = "a table header must start with a key: [section]";
        return line;
      }
      if (where_ == Where::kCode && (c == '{' || c == '}')) {
        reason = "'{' or '}' outside a comment or a string (robot files use [section] tables, not inline ones)";
        return line;
      }
      if (where_ == Where::kCode && (c == '"' || c == '\'') && quote_in_bare_word()) {
        reason = "a quote inside a bare key or value (a string starts after '=', '[', ',', '.' or a blank)";
        return line;
      }
      if (c == ' ' && date_blank_digit()) {
        reason =
            "a word that reads as a date, a blank and one digit (\"1979-05-27 7 \"): the TOML library "
            "mis-scans this even in a comment or a string; write the date another way";
        return line;
      }
      step(c);
      if (c == '\n') ++line;
    }
    return 0;
  }

 private:
  bool at(const char* s) const { return text_.compare(i_, std::char_traits<char>::length(s), s) == 0; }

  /// At a blank (' ') with one digit and then a value terminator or the end
  /// after it, where the word before the blank ends in ten characters (not
  /// counting '_') that start with a digit and have '-' fifth and eighth. That
  /// is what toml++'s value scanner takes for a date written with a space
  /// before its time (parse_value), and the terminator after the digit breaks
  /// its assumption (!is_value_terminator). A value can start anywhere in the
  /// word ("a=1979-05-27"), so the ten are the word's last ten. It is checked
  /// in comments and strings too: the guard's idea of where a string ends need
  /// not be toml++'s ("\"\"\"x\"\"\"\"" closes with a quote inside it), and this
  /// rule then still holds.
  bool date_blank_digit() const {
    const std::size_t d = i_ + 1;
    if (d >= text_.size() || text_[d] < '0' || text_[d] > '9') return false;
    if (d + 1 < text_.size() && !value_terminator(text_[d + 1])) return false;
    char last[kDateLength];
    std::size_t n = 0;
    for (std::size_t k = i_; k > 0 && n < kDateLength; --k) {
      const char b = text_[k - 1];
      if (value_terminator(b)) break;
      if (b != '_') last[kDateLength - 1 - n++] = b;
    }
    return n == kDateLength && last[0] >= '0' && last[0] <= '9' && last[4] == '-' && last[7] == '-';
  }

  /// What ends a value to toml++ (is_value_terminator, in ASCII).
  static bool value_terminator(char c) {
    return c == ' ' || c == '\t' || (c >= '\n' && c <= '\r') || c == ']' || c == '}' || c == ',' || c == '#';
  }

  /// At a quote right after a bare key's or value's character: toml++ reads it
  /// as part of the bare word ("8\"[-------" is a ten-character value to it),
  /// where this scanner would open a string and stop seeing the code after it.
  bool quote_in_bare_word() const {
    if (i_ == 0) return false;
    const char b = text_[i_ - 1];
    return (b >= 'A' && b <= 'Z') || (b >= 'a' && b <= 'z') || (b >= '0' && b <= '9') || b == '_' || b == '-' ||
           b == '+' || b == ':';
  }

  void step(char c) {
    switch (where_) {
      case Where::kCode:
        if (c == '#') where_ = Where::kComment;
        else if (at("\"\"\"")) open(Where::kMultiBasic, 2);
        else if (at("'''")) open(Where::kMultiLiteral, 2);
        else if (c == '"') where_ = Where::kBasic;
        else if (c == '\'') where_ = Where::kLiteral;
        break;
      case Where::kComment:
        if (c == '\n') where_ = Where::kCode;
        break;
      case Where::kBasic:  // single-line: a line break ends it (toml++ reports the error)
        if (c == '\\') ++i_;
        else if (c == '"' || c == '\n') where_ = Where::kCode;
        break;
      case Where::kLiteral:
        if (c == '\'' || c == '\n') where_ = Where::kCode;
        break;
      case Where::kMultiBasic:
        if (c == '\\') ++i_;
        else if (at("\"\"\"")) open(Where::kCode, closing_quotes('"') - 1);
        break;
      case Where::kMultiLiteral:
        if (at("'''")) open(Where::kCode, closing_quotes('\'') - 1);
        break;
    }
  }
  /// The quotes that close a multi-line string at text_[i_]: three, and up to
  /// two more that belong to the string ("""a""""" ends in 'a""').
  std::size_t closing_quotes(char q) const {
    constexpr std::size_t kMost = 5;
    std::size_t n = 0;
    while (n < kMost && i_ + n < text_.size() && text_[i_ + n] == q) ++n;
    return n;
  }
  void open(Where w, std::size_t skip) {
    where_ = w;
    i_ += skip;
  }

  const std::string& text_;
  std::size_t i_ = 0;
  Where where_ = Where::kCode;
};

}  // namespace

Result<void> check_toml_bytes(const std::string& text, const std::string& name, std::size_t max_bytes,
                              const char* kind) {
  if (text.size() > max_bytes) {
    return file_error(Status::kInvalidArgument, kind, name,
                      ": larger than the limit of " + std::to_string(max_bytes) + " bytes");
  }
  const char* reason = "";
  const std::size_t line = Scanner(text).run(reason);
  if (line == 0) return {};
  return file_error(Status::kMalformed, kind, name, " line " + std::to_string(line) + ": " + reason);
}

}  // namespace robotenis::config
