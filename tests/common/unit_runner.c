/* The one Check runner of a test layer: every tests/unit/<layer>/test_<name>.c
 * or .cpp contributes suite_<name>(); the list (CD_SUITES) is generated from
 * the file names by the Makefile's unit_runner. Run from the repository root.
 * CK_FORK stays on (Check's default) so a crash is reported as a failure. */
#include <check.h>
#include <stdlib.h>

#define CD_SUITE(name) Suite *suite_##name(void);
#include CD_SUITES
#undef CD_SUITE

int main(void)
{
	SRunner *sr = srunner_create(NULL);
#define CD_SUITE(name) srunner_add_suite(sr, suite_##name());
#include CD_SUITES
#undef CD_SUITE
	srunner_run_all(sr, CK_NORMAL);
	int failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
