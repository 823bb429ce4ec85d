"""Which tests are `slow`: the fast tier (``python -m pytest -m "not slow"``) leaves them out.

Sorted by measured durations (``--durations``, each file run on its own, niced, on the shared
2-core machine): a test is slow when its call took more than `LIMIT` seconds there, or when it
is a benchmark smoke test (``bench``) or a notebook. Every file keeps its quick tests in the fast
tier, so the fast tier still reaches every module; the full suite (the README's command, which
``.ci/run`` runs) runs everything. `tests/test_fast_tier.py` checks that every name here is a
real test.

Entries are ``(file, test)``: a test function's name (every parametrization) or one
parametrization's full name (``name[param]``); ``(file, "*")`` marks the whole file.
"""

from __future__ import annotations

#: Seconds of a test's call above which it is slow (measured under load: about 2x a quiet machine).
LIMIT = 4.0

SLOW: tuple[tuple[str, str], ...] = (
    ("test_api.py", "test_the_documented_example_of_a_scene_from_code_runs"),
    ("test_api.py", "test_face_colours_become_materials"),
    ("test_api.py", "test_progress_reports_only_finished_tiles"),
    ("test_architecture.py", "test_backends_import_neither_each_other_nor_render"),
    ("test_architecture.py", "test_no_import_cycles"),
    ("test_replicates.py", "test_the_t_quantile_is_scipys"),
    ("test_replicates.py", "test_stderr_matches_the_spread_across_seeds"),
    ("test_replicates.py", "test_adaptive_sampling_under_sobol_stops_on_the_replicates"),
    ("test_stats_tails.py", "test_welch_holds_its_rate_over_hundreds_of_blocks"),
    ("test_stats_tails.py", "test_replicate_t_holds_its_rate_as_the_sobol_check_uses_it"),
    ("test_production.py", "test_adaptive_sampling_bias_is_below_a_tenth_of_a_percent_in_the_furnace"),
    # the class fixture checks four images (a reference and a catalogue): every test that uses it
    ("test_check_batch.py", "test_batch_prints_one_line_per_image"),
    ("test_check_batch.py", "test_batch_csv_has_a_row_per_image_with_its_report"),
    ("test_check_batch.py", "test_batch_page_loads_in_a_real_browser"),
    ("test_check_batch.py", "test_a_render_list_gives_gradescope_one_test_per_required_render"),
    ("test_check_batch.py", "test_several_images_on_the_command_line"),
)


def is_slow(item) -> bool:
    """Whether a collected pytest item is slow (see the module doc)."""
    if item.get_closest_marker("bench") is not None:
        return True
    path = getattr(item, "path", None)
    if path is not None and path.suffix == ".ipynb":
        return True
    file = path.name if path is not None else ""
    base = getattr(item, "originalname", None) or item.name.split("[")[0]
    return any(f == file and t in ("*", base, item.name) for f, t in SLOW)
