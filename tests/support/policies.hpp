// The policies the tests written over every policy run with.
#pragma once

#include <mbkin/linalg/classical_policy.hpp>
#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/linalg/sparse_policy.hpp>

/// Every solver test runs over every policy: TEMPLATE_TEST_CASE(..., MBKIN_TEST_POLICIES). A build
/// may name fewer (the sanitizer job of .ci/run: -DMBKIN_TEST_POLICIES=ClassicalPolicy,SparseLUPolicy).
#ifndef MBKIN_TEST_POLICIES
#define MBKIN_TEST_POLICIES mbkin::ClassicalPolicy, mbkin::EigenPolicy, mbkin::SparseLUPolicy
#endif
