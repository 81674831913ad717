// Check runner for the core layer: every tests/unit/core/test_<name>.cpp
// contributes suite_<name>(); the list comes from the generated header.
#include <check.h>
#include <cstdlib>

#define CD_SUITE(name) extern "C" Suite *suite_##name(void);
#include "test_core_suites.h"
#undef CD_SUITE

int main(void)
{
    SRunner *sr = srunner_create(nullptr);
#define CD_SUITE(name) srunner_add_suite(sr, suite_##name());
#include "test_core_suites.h"
#undef CD_SUITE
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
