#include "scaratune/study/identification_data.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace scaratune {

namespace {

std::string LogWhat(const std::string& file, int line, const std::string& message) {
  return file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + message;
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = line.find(',', begin);
    std::string field = line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    const std::size_t first = field.find_first_not_of(" \t"), last = field.find_last_not_of(" \t");
    out.push_back(first == std::string::npos ? "" : field.substr(first, last - first + 1));
    if (comma == std::string::npos) return out;
    begin = comma + 1;
  }
}

// Where each quantity's columns are: kind ("q", "dq", "tau") -> joint -> column, -1 if absent.
struct ColumnMap {
  int t = -1;
  std::map<std::string, std::vector<int>> joint_columns;
};

// The header's columns, checked against the robot's joints.
ColumnMap MapColumns(const std::vector<std::string>& header, const Chain& chain, const std::string& file) {
  const int n = chain.dof();
  ColumnMap map;
  std::map<std::string, int> highest;  // kind -> highest index seen among "<kind><k>"
  for (const char* kind : {"q", "dq", "tau"}) map.joint_columns[kind].assign(static_cast<std::size_t>(n), -1);
  const auto place = [&](const std::string& kind, int joint, int column, const std::string& name) {
    int& slot = map.joint_columns[kind][static_cast<std::size_t>(joint)];
    if (slot >= 0) {
      throw LogError(file, 1, "columns " + std::to_string(slot + 1) + " (\"" + header[static_cast<std::size_t>(slot)] +
                                  "\") and " + std::to_string(column + 1) + " (\"" + name + "\") are both " + kind +
                                  " of joint " + std::to_string(joint + 1) + " (" + chain.joints[joint].name + ")");
    }
    slot = column;
  };
  for (int c = 0; c < static_cast<int>(header.size()); ++c) {
    const std::string& name = header[static_cast<std::size_t>(c)];
    if (name == "t") {
      if (map.t >= 0) throw LogError(file, 1, "column \"t\" appears twice");
      map.t = c;
      continue;
    }
    for (const std::string kind : {"tau", "dq", "q"}) {
      if (name.compare(0, kind.size(), kind) != 0 || name.size() == kind.size()) continue;
      const std::string rest = name.substr(kind.size());
      if (rest.find_first_not_of("0123456789") == std::string::npos && rest[0] != '0' && rest.size() < 6) {
        const int k = std::stoi(rest);
        highest[kind] = std::max(highest[kind], k);
        if (k <= n) place(kind, k - 1, c, name);
        break;
      }
      if (rest[0] == '_') {
        for (int j = 0; j < n; ++j) {
          if (rest.substr(1) == chain.joints[static_cast<std::size_t>(j)].name) place(kind, j, c, name);
        }
        break;
      }
    }
  }
  const std::string robot = chain.name.empty() ? "the robot" : "the robot " + chain.name;
  for (const char* kind : {"q", "tau", "dq"}) {
    if (highest[kind] > n) {
      throw LogError(file, 1, "the log has " + std::string(kind) + "1.." + kind + std::to_string(highest[kind]) +
                                  ": " + std::to_string(highest[kind]) + " joints, " + robot + " has " +
                                  std::to_string(n));
    }
  }
  if (map.t < 0) throw LogError(file, 1, "missing column \"t\" (the time in seconds)");
  for (const char* kind : {"q", "tau"}) {
    const std::vector<int>& cols = map.joint_columns[kind];
    for (int j = 0; j < n; ++j) {
      if (cols[static_cast<std::size_t>(j)] < 0) {
        int present = 0;
        for (int c : cols) present += c >= 0;
        throw LogError(file, 1, "missing column \"" + std::string(kind) + std::to_string(j + 1) + "\" (or \"" + kind +
                                    "_" + chain.joints[static_cast<std::size_t>(j)].name + "\"): " + robot + " has " +
                                    std::to_string(n) + " joints, the log " + std::to_string(present) + " " + kind +
                                    " columns");
      }
    }
  }
  const std::vector<int>& dq = map.joint_columns["dq"];
  int present = 0;
  for (int c : dq) present += c >= 0;
  if (present > 0 && present < n) {
    for (int j = 0; j < n; ++j) {
      if (dq[static_cast<std::size_t>(j)] < 0) {
        throw LogError(file, 1, "missing column \"dq" + std::to_string(j + 1) + "\": the log has " +
                                    std::to_string(present) + " of the " + std::to_string(n) +
                                    " dq columns (give all or none)");
      }
    }
  }
  if (present == 0) map.joint_columns.erase("dq");
  return map;
}

}  // namespace

LogError::LogError(const std::string& file, int line, const std::string& message)
    : std::runtime_error(LogWhat(file, line, message)), file_(file), line_(line) {}

IdentificationData ParseIdentificationData(const std::string& text, const Chain& chain, const std::string& file) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw LogError(file, 1, "empty file; expected a header line such as t,q1,q2,tau1,tau2");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = SplitFields(line);
  const ColumnMap map = MapColumns(header, chain, file);
  const int n = chain.dof();
  const bool dq = map.joint_columns.count("dq") > 0;
  std::vector<std::vector<double>> rows;
  std::string previous_t;  // the line before's t as written
  for (int number = 2; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) {
      if (in.peek() == EOF) break;  // a blank last line
      throw LogError(file, number, "empty line");
    }
    const std::vector<std::string> fields = SplitFields(line);
    if (fields.size() != header.size()) {
      throw LogError(file, number, std::to_string(fields.size()) + " fields, the header has " +
                                       std::to_string(header.size()));
    }
    std::vector<double> row(fields.size());
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const char* begin = fields[c].c_str();
      char* end = nullptr;
      errno = 0;
      row[c] = std::strtod(begin, &end);
      if (fields[c].empty() || *end != '\0') {
        throw LogError(file, number, header[c] + " is \"" + fields[c] + "\", not a number");
      }
      if (!std::isfinite(row[c])) throw LogError(file, number, header[c] + " is " + fields[c] + ", not a finite number");
    }
    const double t = row[static_cast<std::size_t>(map.t)];
    if (!rows.empty() && !(t > rows.back()[static_cast<std::size_t>(map.t)])) {
      throw LogError(file, number, "t = " + fields[static_cast<std::size_t>(map.t)] +
                                       " does not increase (the line before has " + previous_t + ")");
    }
    previous_t = fields[static_cast<std::size_t>(map.t)];
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw LogError(file, 2, "no samples after the header");
  IdentificationData data;
  data.file = file;
  const int N = static_cast<int>(rows.size());
  data.t.resize(N);
  data.q.resize(N, n);
  data.tau.resize(N, n);
  if (dq) data.dq.resize(N, n);
  for (int k = 0; k < N; ++k) {
    const std::vector<double>& row = rows[static_cast<std::size_t>(k)];
    data.t(k) = row[static_cast<std::size_t>(map.t)];
    for (int j = 0; j < n; ++j) {
      data.q(k, j) = row[static_cast<std::size_t>(map.joint_columns.at("q")[static_cast<std::size_t>(j)])];
      data.tau(k, j) = row[static_cast<std::size_t>(map.joint_columns.at("tau")[static_cast<std::size_t>(j)])];
      if (dq) data.dq(k, j) = row[static_cast<std::size_t>(map.joint_columns.at("dq")[static_cast<std::size_t>(j)])];
    }
  }
  return data;
}

IdentificationData ReadIdentificationData(const std::string& path, const Chain& chain) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LogError(path, 0, "cannot read the log (no such file, or not readable)");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseIdentificationData(text.str(), chain, path);
}

}  // namespace scaratune
