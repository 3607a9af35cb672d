/**
 * @file seed_corpus.hpp
 * @brief Seed inputs of the message-handling fuzz target: valid messages of every type, alone
 *        and in short sequences, so that the fuzzer starts past the deserialisation.
 */
#pragma once

#include <string>

namespace continuum_navigation {
namespace fuzz {

/// Writes the seeds into dir (which must exist), one file per input; returns how many.
int writeSeedCorpus(const std::string& dir);

}  // namespace fuzz
}  // namespace continuum_navigation
