// Number formats and file helpers of the experiments' tables.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace iac::experiments {

// The mean of `v`; NaN when empty.
double Mean(const std::vector<double>& v);
// The sample standard deviation of `v` (n - 1); 0 for one value, NaN for none.
double Std(const std::vector<double>& v);
// `v` with `digits` significant digits (printf %g); "–" for NaN.
std::string F(double v, int digits = 4);
// A share as a whole percentage, "25 %"; "–" for NaN.
std::string Pct(double share);
// "mean ± std" of `v`, each with `digits` significant digits; "–" when empty.
std::string MeanStd(const std::vector<double>& v, int digits = 4);
// Three shares as "a/b/c", two decimals each.
std::string Shares3(double a, double b, double c);

// Writes `text` to `p`, creating its folder. Throws std::runtime_error when
// the file cannot be written.
void WriteText(const std::filesystem::path& p, const std::string& text);
// Prints "[tag] msg" on stderr.
void Log(const std::string& tag, const std::string& msg);

}  // namespace iac::experiments
