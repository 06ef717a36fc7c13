// Drive cycle loading and the built-in ECE-15 urban cycle (UN Regulation 83, Annex 4a,
// elementary urban cycle: 195 s, 1.013 km), defined from its published modal table.
#include "sim/cycle.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hhv::sim {
namespace {

[[noreturn]] void fail(const std::string& path, std::size_t line, const std::string& reason) {
  std::ostringstream s;
  s << path;
  if (line > 0) s << ':' << line;
  s << ": " << reason;
  throw CycleError(s.str());
}

// A field as an error message may quote it: at most 40 characters, non-printable bytes as '?'
// (binary garbage must not reach the terminal).
std::string quotable(const std::string& field) {
  std::string q = field.substr(0, 40);
  for (char& ch : q) {
    if (!std::isprint(static_cast<unsigned char>(ch))) ch = '?';
  }
  return field.size() > 40 ? q + "..." : q;
}

// Parses one numeric field strictly; returns false on junk, NaN or infinity.
bool parse_number(const std::string& field, double& out, std::string& why) {
  const char* begin = field.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin || end != begin + field.size()) {  // also an embedded NUL byte
    why = "not a number: '" + quotable(field) + "'";
    return false;
  }
  if (errno == ERANGE || std::isinf(v)) {
    why = "number out of range: '" + quotable(field) + "'";
    return false;
  }
  if (std::isnan(v)) {
    why = "NaN is not a valid value";
    return false;
  }
  out = v;
  return true;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// One segment of a modal cycle: hold or ramp linearly to `end_kmh` over `duration_s`.
struct Mode {
  double duration_s;
  double end_kmh;
};

// ECE-15 elementary urban cycle, UN R83 Annex 4a Table 1 (operations 1–25), as
// (duration, speed at the end). Gear changes hold speed, except operation 22 (35 → 32 km/h).
constexpr Mode kEce15[] = {
    {11, 0},  {4, 15},  {8, 15},  {2, 10},  {3, 0},   // 1 idle, 2 acc, 3 steady, 4–5 dec
    {21, 0},  {5, 15},  {2, 15},  {5, 32},  {24, 32}, // 6 idle, 7 acc, 8 gear, 9 acc, 10 steady
    {8, 10},  {3, 0},   {21, 0},  {5, 15},  {2, 15},  // 11–12 dec, 13 idle, 14 acc, 15 gear
    {9, 35},  {2, 35},  {8, 50},  {12, 50}, {8, 35},  // 16 acc, 17 gear, 18 acc, 19 steady, 20 dec
    {13, 35}, {2, 32},  {7, 10},  {3, 0},   {7, 0},   // 21 steady, 22 gear, 23–24 dec, 25 idle
};

Cycle from_modes(const char* name, const Mode* modes, std::size_t count) {
  Cycle c;
  c.name = name;
  double t0 = 0, v0 = 0;
  c.time_s.push_back(0);
  c.speed_m_s.push_back(0);
  for (std::size_t i = 0; i < count; ++i) {
    const double v1 = modes[i].end_kmh / 3.6;
    const int n = static_cast<int>(modes[i].duration_s);
    for (int k = 1; k <= n; ++k) {
      c.time_s.push_back(t0 + k);
      c.speed_m_s.push_back(v0 * (n - k) / n + v1 * k / n);  // exact at both ends
    }
    t0 += n;
    v0 = v1;
  }
  return c;
}

}  // namespace

Cycle load_epa_cycle(const std::string& path, double mph_to_m_s) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail(path, 0, "is a directory, not a cycle file");
  // A FIFO would block open() and a device (/dev/zero) would never end: regular files only.
  if (fs::exists(path, ec) && !fs::is_regular_file(path, ec)) {
    fail(path, 0, "is not a regular file (a FIFO, socket or device); give a cycle file");
  }
  std::ifstream in(path);
  if (!in) fail(path, 0, "cannot open the cycle file (does it exist and is it readable?)");
  Cycle c;
  c.name = fs::path(path).stem().string();
  const std::string stem = lower(c.name);
  if (stem == "nycccol") c.name = "NYCC";
  if (stem == "hwycol") c.name = "HWFET";
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (n <= 2) continue;  // two header lines (title; column names), possibly quoted
    std::string trimmed = line;
    trimmed.erase(0, trimmed.find_first_not_of(" \t"));
    if (trimmed.empty()) continue;  // blank lines (e.g. at the end) carry no sample
    std::istringstream fields(trimmed);
    std::string ft, fv, extra;
    fields >> ft >> fv;
    if (fv.empty()) fail(path, n, "missing speed column (expected 'seconds<TAB>mph')");
    if (fields >> extra) fail(path, n, "unexpected third column '" + quotable(extra) + "'");
    double t = 0, v = 0;
    std::string why;
    if (!parse_number(ft, t, why)) fail(path, n, "time: " + why);
    if (!parse_number(fv, v, why)) fail(path, n, "speed: " + why);
    if (t < 0) fail(path, n, "negative time");
    if (v < 0) fail(path, n, "negative speed");
    if (v > 200) fail(path, n, "speed above 200 mph");
    if (!c.time_s.empty() && !(t > c.time_s.back())) fail(path, n, "time does not increase");
    c.time_s.push_back(t);
    c.speed_m_s.push_back(v * mph_to_m_s);
  }
  if (n < 2) fail(path, n, "too short: expected two header lines and samples");
  if (c.time_s.size() < 2) fail(path, n, "fewer than two samples");
  return c;
}

std::vector<std::string> builtin_cycle_names() { return {"ECE15"}; }

Cycle builtin_cycle(const std::string& name) {
  if (lower(name) == "ece15") return from_modes("ECE15", kEce15, std::size(kEce15));
  std::string known;
  for (const auto& k : builtin_cycle_names()) known += (known.empty() ? "" : ", ") + k;
  throw CycleError("unknown built-in cycle '" + name + "' (built-in: " + known +
                   "; or give a path to an EPA schedule file)");
}

Cycle resolve_cycle(const std::string& name_or_path, double mph_to_m_s) {
  for (const auto& k : builtin_cycle_names()) {
    if (lower(k) == lower(name_or_path)) return builtin_cycle(k);
  }
  std::error_code ec;
  if (!std::filesystem::exists(name_or_path, ec)) {
    throw CycleError(name_or_path + ": no such built-in cycle or file (built-in: ECE15)");
  }
  return load_epa_cycle(name_or_path, mph_to_m_s);
}

std::vector<double> backward_difference_acceleration(const Cycle& cycle) {
  std::vector<double> a(cycle.speed_m_s.size(), 0.0);
  for (std::size_t i = 1; i < a.size(); ++i) {
    a[i] = (cycle.speed_m_s[i] - cycle.speed_m_s[i - 1]) / (cycle.time_s[i] - cycle.time_s[i - 1]);
  }
  return a;
}

}  // namespace hhv::sim
