#include "config/thesis_syntax.hpp"

#include <charconv>
#include <cmath>
#include <string>

#include "config/config_error.hpp"

namespace legik {
namespace {

constexpr std::string_view kJointsExample = "e.g. {LASI;LKNE;LANK;LTOE}";
constexpr std::string_view kConstraintsExample = "e.g. {LKNE->[30,30,1,1];LANK->[10,10,10,10]}";

//! A read position in one option value; every error names the option and the 1-based character.
class Cursor {
 public:
  Cursor(std::string_view text, std::string_view option, std::string_view example)
      : text_(text), option_(option), example_(example) {}

  void skip_spaces() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
  }
  [[nodiscard]] bool at_end() const { return pos_ >= text_.size(); }
  [[nodiscard]] char peek() const { return at_end() ? '\0' : text_[pos_]; }
  [[nodiscard]] bool starts_with(std::string_view s) const { return text_.substr(pos_).starts_with(s); }
  void advance(std::size_t n = 1) { pos_ += n; }

  void expect(char c, std::string_view what) {
    skip_spaces();
    if (peek() != c) fail(what);
    advance();
  }

  [[noreturn]] void fail(std::string_view expected, std::string_view hint = {}) const {
    std::string got = at_end() ? std::string("the end of the value") : "'" + std::string(1, text_[pos_]) + "'";
    std::string msg = "expected " + std::string(expected) + " at character " + std::to_string(pos_ + 1) +
                      ", got " + got;
    if (!hint.empty()) msg += "; " + std::string(hint);
    msg += " (" + std::string(example_) + ")";
    throw ConfigError(std::string(option_), msg);
  }

  //! A joint token: everything up to a separator (or "->" when `arrow_ends`), spaces trimmed.
  JointRef joint(bool arrow_ends) {
    skip_spaces();
    const std::size_t start = pos_;
    while (!at_end()) {
      const char c = peek();
      if (c == ';' || c == ',' || c == '{' || c == '}' || c == '[' || c == ']') break;
      if (arrow_ends && starts_with("->")) break;
      advance();
    }
    std::string_view token = text_.substr(start, pos_ - start);
    while (!token.empty() && (token.back() == ' ' || token.back() == '\t')) token.remove_suffix(1);
    if (token.empty()) {
      pos_ = start;
      fail("a joint (a 0-based point index or a point label)");
    }
    return parse_joint_ref(token);
  }

  double angle() {
    skip_spaces();
    const char* first = text_.data() + pos_;
    const char* last = text_.data() + text_.size();
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr == first) fail("an angle in degrees (a number)");
    if (!std::isfinite(value) || value < 0.0 || value > 180.0) {
      throw ConfigError(std::string(option_), "angle " + std::string(first, ptr) + " at character " +
                                                  std::to_string(pos_ + 1) +
                                                  " is out of range: angles are degrees within [0, 180]");
    }
    advance(static_cast<std::size_t>(ptr - first));
    return value;
  }

  void expect_end() {
    skip_spaces();
    if (!at_end()) fail("nothing after the closing '}'");
  }

 private:
  std::string_view text_;
  std::string_view option_;
  std::string_view example_;
  std::size_t pos_ = 0;
};

JointConstraint read_constraint(Cursor& in) {
  JointConstraint c;
  c.joint = in.joint(/*arrow_ends=*/true);
  in.skip_spaces();
  if (!in.starts_with("->")) in.fail("\"->\" between the joint and its angles");
  in.advance(2);
  in.expect('[', "'[' to open the angle list [up,down,left,right]");
  double* angles[] = {&c.up_deg, &c.down_deg, &c.left_deg, &c.right_deg};
  for (int i = 0; i < 4; ++i) {
    if (i > 0) {
      in.skip_spaces();
      if (in.peek() == ';') in.fail("',' between angles", "angles are separated by ',', joints by ';'");
      if (in.peek() == ']') in.fail("',' and 4 angles [up,down,left,right]", "got only " + std::to_string(i));
      in.expect(',', "',' between angles");
    }
    *angles[i] = in.angle();
  }
  in.skip_spaces();
  if (in.peek() == ',') in.fail("']' after the 4th angle", "exactly 4 angles: [up,down,left,right]");
  in.expect(']', "']' to close the angle list");
  return c;
}

}  // namespace

std::vector<JointRef> parse_joint_list(std::string_view text, std::string_view option) {
  Cursor in(text, option, kJointsExample);
  in.expect('{', "'{' to open the joint list");
  std::vector<JointRef> joints;
  for (;;) {
    joints.push_back(in.joint(/*arrow_ends=*/false));
    in.skip_spaces();
    if (in.peek() == '}') break;
    if (in.peek() == ',') in.fail("';' between joints or '}'", "joints are separated by ';', not ','");
    in.expect(';', "';' between joints or '}' to close the list");
  }
  in.advance();
  in.expect_end();
  return joints;
}

std::vector<JointConstraint> parse_joint_constraints(std::string_view text, std::string_view option) {
  Cursor in(text, option, kConstraintsExample);
  in.expect('{', "'{' to open the constraint list");
  std::vector<JointConstraint> out;
  in.skip_spaces();
  if (in.peek() == '}') {
    in.advance();
    in.expect_end();
    return out;
  }
  for (;;) {
    out.push_back(read_constraint(in));
    in.skip_spaces();
    if (in.peek() == '}') break;
    if (in.peek() == ',') in.fail("';' between joints or '}'", "joints are separated by ';', angles by ','");
    in.expect(';', "';' between joints or '}' to close the list");
  }
  in.advance();
  in.expect_end();
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (out[i].joint == out[k].joint) {
        throw ConfigError(std::string(option), "joint " + out[i].joint.text() + " is constrained twice");
      }
    }
  }
  return out;
}

}  // namespace legik
