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
    ("test_cli.py", "test_zero_bounce_exr_is_exactly_the_visible_light_quad"),
    ("test_cli_flags.py", "test_tonemap_srgb_equals_the_api"),
    # (test_bad_scheduler_address_is_a_clear_error takes 10 s, Dask's connect timeout, but stays:
    # it is test_distributed's one fast-tier test, which keeps the Dask backend in the fast tier)
    ("test_distributed.py", "test_a_killed_worker_loses_only_its_tiles"),
    ("test_distributed.py", "test_local_cluster_is_bit_identical_with_adaptive_sampling"),
    ("test_ecosystem.py", "test_denoise_brings_a_noisy_render_closer_to_the_reference"),
    ("test_ecosystem.py", "test_live_rounds_end_bit_identical_to_a_plain_render"),
    ("test_ecosystem.py", "test_aovs_come_from_the_camera_pass"),
    ("test_environment.py", "test_physical_hemisphere_and_importance_agree_under_a_sky"),
    ("test_environment.py", "test_environment_sampler_passes_chi_square"),
    ("test_environment.py", "test_sampled_directions_follow_the_pdf"),
    ("test_figures.py", "test_the_set_on_two_dask_workers_is_bit_identical"),
    ("test_figures.py", "test_a_resumed_set_equals_an_uninterrupted_one"),
    ("test_figures.py", "test_a_finished_set_is_skipped"),
    ("test_golden.py", "test_render_is_bit_identical_to_the_golden_image[sobol_recursive_physical_mis]"),
    ("test_golden.py", "test_render_is_bit_identical_to_the_golden_image[recursive_physical_mis]"),
    ("test_golden.py", "test_render_is_bit_identical_to_the_golden_image[recursive_cs184]"),
    ("test_golden.py", "test_render_is_bit_identical_to_the_golden_image[sobol_cs184_hemisphere_adaptive]"),
    ("test_integrators.py", "test_mis_agrees_with_plain_light_sampling"),
    ("test_material_angles.py", "test_glass_slab_at_every_angle[reflected-cs184]"),
    ("test_material_angles.py", "test_glass_slab_at_every_angle[reflected-physical]"),
    ("test_material_angles.py", "test_microfacet_floor_under_a_sky_at_every_angle"),
    ("test_integrators.py", "test_mis_with_an_environment_and_less_noise_on_glossy_metal"),
    ("test_integrators.py", "test_russian_roulette_rules_are_unbiased"),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-light=3-mode=physical-mis=True-sampler=sobol]",
    ),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-light=4-mode=cs184-sampler=sobol]",
    ),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-sample=False-bounces=True-mode=cs184]",
    ),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-sample=False-bounces=True-mode=physical]",
    ),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-sample=True-bounces=False-mode=cs184]",
    ),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-sample=True-bounces=False-mode=physical]",
    ),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-sample=True-bounces=True-mode=cs184]",
    ),
    (
        "test_integrators.py",
        "test_wavefront_traces_the_recursive_paths[depth=5-sample=True-bounces=True-mode=physical]",
    ),
    ("test_interop.py", "test_exported_xml_with_refraction_and_ambient_renders_like_physical_mode"),
    ("test_interop.py", "test_exported_xml_with_an_environment_map_and_glass"),
    ("test_replicates.py", "test_stderr_matches_the_spread_across_seeds"),
    ("test_replicates.py", "test_adaptive_sampling_under_sobol_stops_on_the_replicates"),
    ("test_stats_tails.py", "test_welch_holds_its_rate_over_hundreds_of_blocks"),
    ("test_lights.py", "test_hemisphere_and_importance_agree_in_physical_mode"),
    ("test_lights.py", "test_emissive_triangles_sampler_follows_its_pdf"),
    ("test_modes.py", "test_only_the_mth_bounce_agrees_with_mitsuba"),
    ("test_modes.py", "test_mis_agrees_with_mitsuba"),
    ("test_modes.py", "test_microfacet_agrees_with_mitsuba"),
    ("test_modes.py", "test_hemisphere_sampling_agrees_with_mitsuba"),
    ("test_modes.py", "test_physical_mode_agrees_with_mitsuba"),
    ("test_modes.py", "test_mirror_and_glass_agree_with_mitsuba"),
    ("test_modes.py", "test_point_light_agrees_with_mitsuba"),
    ("test_modes.py", "test_environment_map_agrees_with_mitsuba"),
    ("test_output.py", "test_srgb_tonemap_known_values"),
    ("test_policies.py", "test_non_utf8_file_names_work_everywhere"),  # a gi-check reference
    ("test_production.py", "test_adaptive_sampling_bias_is_below_a_tenth_of_a_percent_in_the_furnace"),
    ("test_textures.py", "test_stochastic_bilinear_filtering_has_the_bilinear_mean"),
    ("test_mesh_shading.py", "test_the_recursive_integrator_keeps_the_box_sealed_too"),
    ("test_production.py", "test_same_seed_is_bit_identical_for_any_threads_and_batch"),
    ("test_production.py", "test_tiling_never_changes_the_image"),
    ("test_production.py", "test_adaptive_sampling_stops_flat_regions_early_and_keeps_the_mean"),
    ("test_production.py", "test_memory_is_bounded_by_the_batch_not_the_samples"),
    ("test_production.py", "test_signal_saves_the_samples_so_far"),
    ("test_production.py", "test_checkpoint_and_resume_continue_exactly"),
    ("test_robustness.py", "test_fuzzed_scenes_load_or_raise_scene_error"),
    ("test_robustness.py", "test_random_interruptions_leave_complete_files_or_none"),
    ("test_samplers.py", "test_sobol_has_less_error_at_equal_spp"),
    ("test_samplers.py", "test_sobol_and_independent_images_agree_in_expectation"),
    ("test_selftest.py", "test_check_passes_with_its_power[furnace_depths]"),
    ("test_selftest.py", "test_check_passes_with_its_power[furnace_rr_rules]"),
    ("test_selftest.py", "test_check_passes_with_its_power[adaptive_sampling]"),
    ("test_selftest.py", "test_check_passes_with_its_power[thin_lens]"),
    ("test_selftest.py", "test_check_passes_with_its_power[recursive_alone]"),
    ("test_selftest.py", "test_check_passes_with_its_power[area_light]"),
    ("test_selftest.py", "test_check_passes_with_its_power[ambient_light]"),
    ("test_selftest.py", "test_check_passes_with_its_power[emissive_sphere]"),
    ("test_selftest.py", "test_check_passes_with_its_power[emissive_mesh]"),
    ("test_selftest.py", "test_check_passes_with_its_power[environment_map]"),
    ("test_selftest.py", "test_check_passes_with_its_power[glass_slab]"),
    ("test_selftest.py", "test_check_passes_with_its_power[microfacet]"),
    ("test_selftest.py", "test_check_passes_with_its_power[sampler_uniformity]"),
    ("test_selftest.py", "test_check_passes_with_its_power[sampler_independence]"),
    ("test_selftest.py", "test_check_passes_with_its_power[sobol_points]"),
    ("test_selftest.py", "test_check_passes_with_its_power[sobol_unbiased]"),
    (
        "test_selftest.py",
        "test_teeth_area_light_pdf_quirk_in_physical_mode",
    ),  # one slow check run (its check measured above 4 s)
    (
        "test_selftest.py",
        "test_teeth_russian_roulette_without_dividing",
    ),  # one slow check run (its check measured above 4 s)
    (
        "test_selftest.py",
        "test_teeth_glass_radiance_scaling_swapped",
    ),  # one slow check run (its check measured above 4 s)
    (
        "test_selftest.py",
        "test_teeth_microfacet_lambda_constant",
    ),  # one slow check run (its check measured above 4 s)
    (
        "test_selftest.py",
        "test_teeth_correlated_streams",
    ),  # one slow check run (its check measured above 4 s)
    (
        "test_selftest.py",
        "test_teeth_sobol_points_not_uniform",
    ),  # one slow check run (its check measured above 4 s)
    (
        "test_selftest.py",
        "test_teeth_sobol_light_set_not_stratified",
    ),  # one slow check run (its check measured above 4 s)
    ("test_stats.py", "test_false_alarm_rate_is_as_stated"),
    ("test_stats.py", "test_power_is_as_stated"),
    ("test_stats.py", "test_chi_square_power_is_shown_by_simulation"),
    ("test_production.py", "test_a_region_cell_has_the_full_frames_expectation"),
    ("test_environment.py", "test_a_map_varying_along_both_axes_lights_a_plane_as_its_quadrature"),
    # gi-check at 120 x 90: each renders (or waits for) a reference and its catalogue
    ("test_check.py", "test_each_mistake_is_named_small"),
    ("test_check.py", "test_a_black_image_is_its_own_plain_answer"),
    ("test_check.py", "test_a_cell_rendered_with_p_is_checked_as_that_cell"),
    ("test_check.py", "test_correct_images_pass"),
    ("test_check.py", "test_a_uniform_two_percent_error_is_detected"),
    ("test_check.py", "test_a_uniform_scale_is_its_own_model"),
    ("test_check.py", "test_cli_differs_and_names_the_mistake"),
    ("test_check.py", "test_cli_match_then_cached_with_report_and_json"),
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
