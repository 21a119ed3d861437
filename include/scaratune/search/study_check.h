// The rules of a study that only the search backends can judge: whether NLopt
// knows the algorithm and takes it (the gradient algorithms need a cost with a
// gradient, gradient.h), and pagmo's own verdict on the algorithm and its
// options (a dry run on the study's dimension, objectives and constraints).
// The study reader (study/spec.h) knows no optimizer library; every command
// that searches, validates or resolves a study calls CheckSearch after
// LoadStudy/ParseStudy, and Tune and RunPareto call it on entry.
#pragma once

#include <string>

#include "scaratune/study/spec.h"

namespace scaratune {

// Throws SpecError (file, JSON pointer of the field, what is wrong) at the
// first rule the study breaks; returns if it keeps them all (or has no tuning).
void CheckSearch(const Study& study, const std::string& file);

// LoadStudy(path) or ParseStudy(document, file), then CheckSearch: what the
// CLI and the Python module load.
Study LoadSearchableStudy(const std::string& path);
Study ParseSearchableStudy(const nlohmann::json& document, const std::string& file);

}  // namespace scaratune
