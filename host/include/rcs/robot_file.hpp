// Parser of the robot file format (see host/robots/arm2.robot):
//   key = value        value: a number (strtod, whole token) or a bare word
//   key = [v1, v2]     a list of numbers
//   # comment          to the end of the line
//   extends = NAME     (load_robot_file) start from the sibling file NAME.robot:
//                      its keys, then this file's, which replace them (one
//                      level: the base file extends nothing)
// Syntax errors and duplicate keys throw std::runtime_error("file:line: why").
// Which keys are allowed is the model loader's business (load_arm2).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace rcs {

class RobotFile {
 public:
  enum class Kind { Number, String, Vector };
  struct Entry {
    Kind kind = Kind::Number;
    double num = 0.0;
    std::string str;
    std::vector<double> vec;
    int line = 0;
    std::string file;   // where it was written (a base file's keys keep theirs)
  };

  // Parses text; `name` is used in messages (the file path).
  static RobotFile parse(const std::string& text, const std::string& name);

  const std::string& path() const { return path_; }
  bool has(const std::string& key) const { return entries_.count(key) != 0; }
  const std::vector<std::string>& keys() const { return keys_; }  // file order
  int line(const std::string& key) const { return get(key).line; }
  std::string where(const std::string& key) const;  // "file:line"
  // This file's keys over base's (`extends`): base's order, then new keys.
  RobotFile over(const RobotFile& base) const;

  // Typed accessors; a missing key or a value of the wrong kind/length throws
  // with file:line.
  double number(const std::string& key) const;
  std::vector<double> vector(const std::string& key, std::size_t expected_size) const;
  const std::string& string(const std::string& key) const;

 private:
  const Entry& get(const std::string& key) const;
  std::string path_;
  std::vector<std::string> keys_;
  std::map<std::string, Entry> entries_;
};

// Reads and parses a file; cannot-open is an error too.
RobotFile load_robot_file(const std::string& path);

// The simulator's own keys, which every model's loader accepts and leaves to
// rcs-sim: sim_integrator (rk4 or tsit5) and sim_substeps, its steps per
// control period (docs/integrator.md).
inline bool is_simulator_key(const std::string& key) { return key == "sim_substeps" || key == "sim_integrator"; }

}  // namespace rcs
