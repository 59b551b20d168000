"""The explorer's background runs: the wear simulation and the track what-if study.

Both go through :class:`corrcore_app.runner.StudyRunner` (steps in a worker thread, progress,
cancel, cache by parameters); the wear run's steps come from a subprocess
(:mod:`corrcore_app.wear`). Page updates go through ``self._ui`` so they are applied on the session's
document with its lock. Mixed into :class:`corrcore_app.explorer.CorrugationExplorer`.
"""

from __future__ import annotations

import dataclasses

from corrcore.errors import InputError
from corrcore_app import compute as C
from corrcore_app.runner import Cancelled

STUDY_FACTORS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0)


class ExplorerRuns:
    """Run / progress / cancel for the wear simulation and the track study."""

    async def run_study(self, *events) -> list:
        """The track what-if study in the background: one curve per factor of STUDY_FACTORS."""
        base, parameter = self.track_inputs(), self.study_parameter
        key = (base, parameter, STUDY_FACTORS)
        self.study_results = []
        self._ui(self._study_started)

        def on_step(done, total, part):
            self.study_results.append(part)
            self._ui(self._study_step, done, total, parameter, list(self.study_results))
        results, message = [], ""
        try:
            results = await self.runner.run(key, lambda: C.track_study_steps(base, parameter, STUDY_FACTORS),
                                            len(STUDY_FACTORS), on_step)
            message = f"Done: {len(results)} track models ({parameter})."
        except Cancelled:
            message = f"Cancelled after {len(self.study_results)} of {len(STUDY_FACTORS)} models."
        except Exception as exc:
            self._ui(self._report, exc)
        self._ui(self._study_finished, message)
        return results

    def _study_started(self) -> None:
        self.study.clear()
        self._progress.visible, self._progress.value = True, 0
        self._study_status.object = "Running ..."
        self._study_buttons(running=True)

    def _study_step(self, done, total, parameter, results) -> None:
        self._progress.value = int(100 * done / total)
        self.study.set_lines([r["f"] for r in results], [r["midspan"] for r in results],
                             [f"{parameter} = {r['value']:.4g}" for r in results])

    def _study_finished(self, message: str) -> None:
        if message:
            self._study_status.object = message
        self._study_buttons(running=False)

    def wear_inputs(self):
        """The WearInputs of the current state (SI); InputError if the roughness is not periodic."""
        from corrcore_app.wear import WearInputs
        n_bays, _ = C.periodic_bays(self.wavelength_cm, self.sleeper_spacing_m)
        track = dataclasses.replace(self.track_inputs(), n_bays=n_bays)
        return WearInputs(self._key(), C.MODEL_KINDS[self.model_kind], self.stress_stiffening,
                          self.damping_percent / 100.0, self.speed_kmh / 3.6, self.wavelength_cm / 100.0,
                          self.amplitude_um * 1e-6, track, int(self.n_simulations), float(self.wear_factor))

    async def run_wear(self, *events) -> list:
        """The wear run in the background (corrcore_app.wear: the coupled simulation in a subprocess):
        forces, wear per passage, then the profile after each of n_simulations x factor passages."""
        from corrcore_app.wear import total_steps, wear_steps
        try:
            inputs = self.wear_inputs()
            if inputs.speed_m_s <= 0:
                raise InputError("speed = 0 km/h: the wear simulation needs a moving wheelset (speed > 0)")
        except InputError as exc:
            self._ui(self._report, exc)
            return []
        total = total_steps(inputs)
        self.wear_results = []
        profiles: list = []
        case = self.paper_case()
        seen: dict = {}
        self._ui(self._wear_started)

        def on_step(done, total_, part):
            kind, data = part
            self.wear_results.append(part)
            if kind == "profile":
                profiles.append(data)
            if kind in ("passage", "profile"):
                seen[kind] = data
            self._ui(self._wear_step, done, total_, kind, data, list(profiles), dict(seen))
        results, message = [], ""
        try:
            results = await self.wear_runner.run(inputs, lambda: wear_steps(inputs, self.wear_runner.cancelled),
                                                 total, on_step)
            message = (f"Done: {inputs.simulations} simulations x {inputs.factor:g} = "
                       f"{inputs.simulations * inputs.factor:g} passages.")
            if case and "profile" in seen and "passage" in seen:
                self.case_growth[case] = {"growth": seen["profile"]["growth"], "passage": seen["passage"]}
        except Cancelled:
            message = f"Cancelled after {len(profiles)} of {inputs.simulations} simulations."
        except Exception as exc:
            self._ui(self._report, exc)
            message = "Failed (see the message above); the plots show what was computed."
        self._ui(self._wear_finished, message)
        return results

    def _wear_started(self) -> None:
        self.wear.clear()
        self._wear_growth.object = ""
        self._wear_progress.visible, self._wear_progress.value = True, 0
        self._wear_status.object = ("Running: building the coupled model and letting it settle over the lead-in "
                                    "(3 / (zeta omega): 10 - 20 s for the paper cases) ...")
        self._wear_button.disabled, self._wear_cancel.disabled = True, False

    def paper_case(self) -> str | None:
        """The paper case (a key of CASES) the operating point is, or None."""
        from corrcore_app.layout import CASES
        for name, (wavelength_cm, speed_kmh) in CASES.items():
            if abs(self.wavelength_cm - wavelength_cm) < 1e-9 and abs(self.speed_kmh - speed_kmh) < 1e-9:
                return name
        return None

    def _wear_step(self, done, total, kind, data, profiles, seen=None) -> None:
        self._wear_progress.value = int(100 * done / total)
        if kind in ("forces", "rigid"):
            self.wear.set_forces(data, rigid=(kind == "rigid"))
            self._wear_status.object = "Running: one passage recorded" + (" (rigid)" if kind == "rigid" else "")
        elif kind == "passage":
            self.wear.set_passage(data)
        elif kind == "profile":
            self.wear.set_profiles(profiles)
            self._wear_status.object = (f"Running: simulation {data['k']} of {data['total']} "
                                        f"({data['passages']:g} passages)")
            from corrcore_app.wear import growth_text
            self._wear_growth.object = growth_text(data["growth"], data["passages"], (seen or {}).get("passage"))

    def _wear_finished(self, message: str) -> None:
        from corrcore_app.wear import comparison_text
        self._wear_status.object = message
        comparison = comparison_text(self.case_growth)
        if comparison and comparison not in self._wear_growth.object:
            self._wear_growth.object = (self._wear_growth.object + "\n\n" + comparison).strip()
        self._wear_button.disabled, self._wear_cancel.disabled = False, True

    def cancel_study(self, *events) -> None:
        self.runner.cancel()

    def _study_buttons(self, running: bool) -> None:
        self._run_button.disabled = running
        self._cancel_button.disabled = not running

    # -- layout ----------------------------------------------------------------------------------
