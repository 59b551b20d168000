"""The sidebar's inputs in the URL query (corrcore_app.url_state.UrlLink), with Panel's own Location
object and a timer run by hand: a link's values reach the state (an invalid one is refused on its
own and the query then shows what the state took); the state's changes reach the query once they
have settled, as one write; a later change of the query (the browser's history) reaches the state.
"""

from __future__ import annotations

import pytest
from _settle_timer import SettleTimer
from panel.io.location import Location

from corrcore_app.inputs import SIDEBAR_INPUTS
from corrcore_app.state import ExplorerState
from corrcore_app.url_state import UrlLink


@pytest.fixture()
def link():
    def make(search=""):
        state, timer, refused = ExplorerState(), SettleTimer(), []
        location = Location(search=search)
        return UrlLink(state, SIDEBAR_INPUTS, location, timer.later, refused.append), location, timer, refused
    return make


def test_a_link_sets_the_state_and_an_invalid_value_is_refused_on_its_own(link):
    url, location, timer, refused = link("?speed_kmh=150&wavelength_cm=15.6&pad_stiffness_MN_m=700&geometry=bogus"
                                         "&damping_percent=99")
    state = url.state
    assert (state.speed_kmh, state.wavelength_cm, state.pad_stiffness_MN_m) == (150.0, 15.6, 700.0)
    assert state.geometry == "paper" and state.damping_percent == ExplorerState.param.damping_percent.default
    assert refused == [{"geometry": "bogus", "damping_percent": 99.0}]
    assert "geometry=paper" in location.search and f"damping_percent={state.damping_percent}" in location.search


def test_the_query_follows_the_state_once_it_has_settled(link):
    url, location, timer, refused = link()
    state, searches = url.state, []
    location.param.watch(lambda e: searches.append(e.new), "search")
    for v in (110.0, 120.0, 130.0, 140.0):                 # a drag: several steps within the delay
        state.speed_kmh = v
    assert searches == [] and len(timer.waiting) == 1      # nothing yet, one timer
    state.speed_kmh = 150.0                                # moved again before the timer fired: wait again
    assert timer.run() == 1 and searches == [] and len(timer.waiting) == 1
    assert timer.run() == 1 and not timer.waiting          # still for a whole delay: written, once
    assert len(searches) == 1 and "speed_kmh=150.0" in searches[0]
    state.wavelength_cm = 12.3
    timer.run()
    assert "wavelength_cm=12.3" in location.search and "speed_kmh=150.0" in location.search


def test_a_later_query_reaches_the_state(link):
    url, location, timer, refused = link()
    location.search = "?speed_kmh=175&geometry=thin-disc"
    assert url.state.speed_kmh == 175.0 and url.state.geometry == "thin-disc" and refused == []
