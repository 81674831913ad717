/* Check runner of the daemon layer: run from the repository root. */
#include <stdlib.h>
#include "suites.h"

int main(void)
{
	SRunner *sr = srunner_create(suite_ring());
	srunner_add_suite(sr, suite_hist());
	srunner_add_suite(sr, suite_files());
	srunner_add_suite(sr, suite_health());
	srunner_add_suite(sr, suite_config());
	srunner_add_suite(sr, suite_notify());
	srunner_add_suite(sr, suite_replay());
	srunner_add_suite(sr, suite_commands());
	srunner_add_suite(sr, suite_rt());
	srunner_add_suite(sr, suite_badsensor());
	srunner_add_suite(sr, suite_events());
	srunner_add_suite(sr, suite_logs());
	srunner_add_suite(sr, suite_lcmcheck());
	srunner_add_suite(sr, suite_fuzz());
	srunner_add_suite(sr, suite_scenario());
	srunner_add_suite(sr, suite_outputs());
	srunner_run_all(sr, CK_NORMAL);
	int failed = srunner_ntests_failed(sr);
	srunner_free(sr);
	return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
