#include "services/experiments/format.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace iac::experiments {

double Mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double Std(const std::vector<double>& v) {
  if (v.size() < 2) return v.empty() ? NAN : 0.0;
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

std::string F(double v, int digits) {
  if (std::isnan(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::string Pct(double share) {
  if (std::isnan(share)) return "–";
  char b[32];
  std::snprintf(b, sizeof b, "%.0f %%", 100.0 * share);
  return b;
}

std::string MeanStd(const std::vector<double>& v, int digits) {
  if (v.empty()) return "–";
  return F(Mean(v), digits) + " ± " + F(Std(v), digits);
}

std::string Shares3(double a, double b, double c) {
  char s[64];
  std::snprintf(s, sizeof s, "%.2f/%.2f/%.2f", a, b, c);
  return s;
}

void WriteText(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream f(p);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + p.string());
}

void Log(const std::string& tag, const std::string& msg) {
  std::fprintf(stderr, "[%s] %s\n", tag.c_str(), msg.c_str());
}

}  // namespace iac::experiments
