"""The planners' bounded memo: built once per key, the oldest (or least recently asked for)
entry dropped past its size."""

from picksim.planner.collision.bounded_cache import BoundedCache


def _count(cache: BoundedCache, keys) -> list[int]:
    built: list[int] = []
    for k in keys:
        cache.get(k, lambda k=k: built.append(k) or None)
    return built


def test_first_in_first_out():
    cache = BoundedCache(2)
    assert _count(cache, [1, 2, 1, 3, 1, 2]) == [1, 2, 3, 1, 2]  # 3 dropped 1, then 1 dropped 2
    assert len(cache) == 2


def test_least_recently_asked_for_goes_first():
    cache = BoundedCache(2, lru=True)
    assert _count(cache, [1, 2, 1, 3, 1, 2]) == [1, 2, 3, 2]  # asking for 1 kept it over 2
    cache.clear()
    assert len(cache) == 0 and _count(cache, [1]) == [1]


def test_a_value_of_none_is_cached_too():
    cache = BoundedCache(4)
    assert _count(cache, [7, 7, 7]) == [7]
