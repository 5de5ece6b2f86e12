#include "rcs/robot_file.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace rcs {
namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

[[noreturn]] void fail(const std::string& name, int line, const std::string& why) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + why);
}

bool is_ident(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

// A token that starts like a number must be one, entirely: "0.1x" is an
// error, not the number 0.1 nor the word "0.1x". Non-finite values are refused.
bool looks_numeric(const std::string& t) {
  const char c = t[0];
  return std::isdigit(static_cast<unsigned char>(c)) || c == '+' || c == '-' || c == '.';
}

double parse_number(const std::string& t, const std::string& name, int line) {
  if (t.empty()) fail(name, line, "empty value");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0') fail(name, line, "bad number '" + t + "'");
  if (errno == ERANGE || !std::isfinite(v)) fail(name, line, "number out of range '" + t + "'");
  return v;
}

bool is_bare_word(const std::string& t) {
  if (!std::isalpha(static_cast<unsigned char>(t[0]))) return false;
  for (char c : t)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/'))
      return false;
  return true;
}

}  // namespace

RobotFile RobotFile::parse(const std::string& text, const std::string& name) {
  RobotFile f;
  f.path_ = name;
  std::istringstream in(text);
  std::string raw;
  int lineno = 0;
  while (std::getline(in, raw)) {
    ++lineno;
    const std::string s = trim(raw.substr(0, raw.find('#')));
    if (s.empty()) continue;
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos) fail(name, lineno, "missing '=' in '" + s + "'");
    const std::string key = trim(s.substr(0, eq));
    const std::string val = trim(s.substr(eq + 1));
    if (!is_ident(key)) fail(name, lineno, "bad key '" + key + "'");
    if (val.empty()) fail(name, lineno, "missing value for '" + key + "'");
    auto it = f.entries_.find(key);
    if (it != f.entries_.end())
      fail(name, lineno, "duplicate key '" + key + "' (first at line " + std::to_string(it->second.line) + ")");

    Entry e;
    e.line = lineno;
    e.file = name;
    if (val[0] == '[') {
      if (val.back() != ']') fail(name, lineno, "list for '" + key + "' lacks a closing ']'");
      const std::string inner = val.substr(1, val.size() - 2);
      if (trim(inner).empty()) fail(name, lineno, "empty list for '" + key + "'");
      e.kind = Kind::Vector;
      std::size_t pos = 0;
      for (;;) {
        const std::size_t comma = inner.find(',', pos);
        const std::string tok = trim(inner.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
        if (tok.empty()) fail(name, lineno, "empty element in list for '" + key + "'");
        e.vec.push_back(parse_number(tok, name, lineno));
        if (comma == std::string::npos) break;
        pos = comma + 1;
      }
    } else if (looks_numeric(val)) {
      e.kind = Kind::Number;
      e.num = parse_number(val, name, lineno);
    } else if (is_bare_word(val)) {
      e.kind = Kind::String;
      e.str = val;
    } else {
      fail(name, lineno, "bad value '" + val + "' for '" + key + "' (a number, a bare word or [list])");
    }
    f.keys_.push_back(key);
    f.entries_.emplace(key, std::move(e));
  }
  return f;
}

std::string RobotFile::where(const std::string& key) const {
  const Entry& e = get(key);
  return e.file + ":" + std::to_string(e.line);
}

RobotFile RobotFile::over(const RobotFile& base) const {
  RobotFile f = base;
  f.path_ = path_;
  for (const std::string& k : keys_) {
    if (k == "extends") continue;
    if (!f.entries_.count(k)) f.keys_.push_back(k);
    f.entries_[k] = entries_.at(k);
  }
  return f;
}

const RobotFile::Entry& RobotFile::get(const std::string& key) const {
  auto it = entries_.find(key);
  if (it == entries_.end()) throw std::runtime_error(path_ + ": missing key '" + key + "'");
  return it->second;
}

double RobotFile::number(const std::string& key) const {
  const Entry& e = get(key);
  if (e.kind != Kind::Number) fail(e.file, e.line, "'" + key + "' must be a single number");
  return e.num;
}

std::vector<double> RobotFile::vector(const std::string& key, std::size_t expected_size) const {
  const Entry& e = get(key);
  if (e.kind != Kind::Vector) fail(e.file, e.line, "'" + key + "' must be a list [..] of numbers");
  if (e.vec.size() != expected_size)
    fail(e.file, e.line, "'" + key + "' must have " + std::to_string(expected_size) + " values, got " +
                            std::to_string(e.vec.size()));
  return e.vec;
}

const std::string& RobotFile::string(const std::string& key) const {
  const Entry& e = get(key);
  if (e.kind != Kind::String) fail(e.file, e.line, "'" + key + "' must be a bare word");
  return e.str;
}

namespace {

RobotFile read_robot_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return RobotFile::parse(ss.str(), path);
}

}  // namespace

RobotFile load_robot_file(const std::string& path) {
  RobotFile f = read_robot_file(path);
  if (!f.has("extends")) return f;
  const std::string& name = f.string("extends");
  if (name.find('/') != std::string::npos) fail(path, f.line("extends"), "extends names a robot file of this folder, not a path");
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const RobotFile base = read_robot_file(dir + name + ".robot");
  if (base.has("extends")) fail(base.path(), base.line("extends"), "a base robot file extends nothing (one level)");
  return f.over(base);
}

}  // namespace rcs
