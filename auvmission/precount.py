"""Cheap lower bounds of the vertices of an area file and of the soundings of a CSV bathymetry,
counted on the raw text before it is parsed.

A 60 MB area file takes gigabytes and tens of seconds to parse before its vertex count can be
checked against ``MAX_AREA_VERTICES``; these counts look at the text only (C-speed string and
regular-expression scans, no list of the values) and stop as soon as they pass ``stop``. Each is a
lower bound of what the reader would count on well-formed files. Where a file holds constructs
that could make the raw count pass the parsed one (a KML ``Update``, ``CDATA`` or ``ENTITY``; a
GeoJSON ``MultiLineString``), the count is 0 and the reader's own limit stands. Two cases can
still count more than the reader, near the limit only: arrays of numbers three deep under a
``"coordinates"`` key inside a GeoJSON feature's properties, and rings of a malformed KML outside
any Polygon.
"""

from __future__ import annotations

import re

__all__ = ["csv_rows", "geojson_vertices", "kml_vertices", "soundings", "wkt_vertices"]

#: A line that is a CSV row: not blank, not only separators, not a ``#`` comment, not starting with
#: a quote (a quoted first cell may be a comment).
_ROW = re.compile(r'^[ \t,]*[^\s,#"]', re.MULTILINE)
_QUOTED = re.compile(r'"[^"]*"')


def _unquoted(text: str) -> str:
    """The text with each quoted span (which may hold line breaks) replaced by ``#``."""
    return _QUOTED.sub("#", text) if '"' in text else text


def csv_rows(text: str, stop: int) -> int:
    """At least how many vertex rows a ``lat,lon`` CSV area holds (its header line not counted),
    counting to ``stop`` at most."""
    n = 0
    for _ in _ROW.finditer(_unquoted(text)):
        n += 1
        if n > stop:  # one more: the first row may be the header
            break
    return max(n - 1, 0)


def soundings(text: str, stop: int) -> int:
    """At least how many soundings an ``x,y,depth`` CSV bathymetry holds: the rows from the first
    one that reads as three numbers (lines before it may be headers; none among the first
    thousand rows: 0), counting to ``stop`` at most."""
    text = _unquoted(text)
    n = 0
    for row, match in enumerate(_ROW.finditer(text)):
        if n == 0:
            if row == 1000:
                return 0
            end = text.find("\n", match.start())
            line = text[match.start() : end if end >= 0 else len(text)].splitlines()[0]
            try:
                cells = [float(c) for c in line.split(",")[:3]]
            except ValueError:
                continue
            if len(cells) < 3:
                continue
        n += 1
        if n >= stop:
            break
    return n


def wkt_vertices(text: str) -> int:
    """At least how many vertices a WKT POLYGON or MULTIPOLYGON holds: its commas separate them
    (and its rings and polygons, one vertex fewer each, the closing vertices being written), one
    more than the commas, less one for each ``EMPTY`` member."""
    return max(text.count(",") + 1 - text.lower().count("empty"), 0)


_KML_UNSURE = re.compile(r"<!\[CDATA\[|<!ENTITY|<(?:[\w.-]+:)?Update\b")
_KML_COMMENT = re.compile(r"<!--.*?-->", re.DOTALL)
_KML_BOUNDARY = re.compile(r"<((?:[\w.-]+:)?(?:outer|inner)BoundaryIs)\b[^>]*>")
_KML_RING = re.compile(r"<((?:[\w.-]+:)?LinearRing)\b[^>]*>")
_KML_COORDINATES = re.compile(r"<(?:[\w.-]+:)?coordinates(?:\s[^>]*)?(?<!/)>([^<]*)<")
_KML_LONG_TUPLE = re.compile(r",[^\s,<]*,[^\s,<]*,")  # a tuple of four numbers or more


def kml_vertices(text: str, stop: int) -> int:
    """At least how many vertices the Polygons of a KML document hold: in the first
    ``coordinates`` of each ``LinearRing`` of an outer or inner boundary, half the commas (a tuple
    is lon,lat or lon,lat,alt), counting to ``stop`` at most."""
    if _KML_UNSURE.search(text):
        return 0
    if "<!--" in text:
        text = _KML_COMMENT.sub("", text)
    n = 0
    pos = 0
    while boundary := _KML_BOUNDARY.search(text, pos):
        # the element's end: a string search for its closing tag (a lazy regex is ten times slower)
        boundary_end = text.find(f"</{boundary.group(1)}", boundary.end())
        if boundary_end < 0:
            break
        at = boundary.end()
        while ring := _KML_RING.search(text, at, boundary_end):
            ring_end = text.find(f"</{ring.group(1)}", ring.end(), boundary_end)
            if ring_end < 0:
                break
            coords = _KML_COORDINATES.search(text, ring.end(), ring_end)
            at = ring_end
            if coords is None:
                continue
            start, end = coords.span(1)
            if _KML_LONG_TUPLE.search(text, start, end):
                return 0  # a tuple with more commas than lon,lat,alt: half the commas is no bound
            n += text.count(",", start, end) // 2
            if n >= stop:
                return n
        pos = boundary_end
    return n


_GEOJSON_UNSURE = re.compile(r'"MultiLineString"')
#: The value of a ``coordinates`` member that is an array of arrays of arrays: a Polygon's or a
#: MultiPolygon's (a MultiLineString's too, hence _GEOJSON_UNSURE).
_GEOJSON_RINGS = re.compile(r'"coordinates"\s*:\s*(?=\[\s*\[\s*\[)')
_GEOJSON_VERTEX = re.compile(r"\[\s*-?\d")  # an array that opens on a number
_GEOJSON_POLYGON_END = re.compile(r"\]\s*\]\s*\]")
_GEOJSON_NEXT_POLYGON = re.compile(r"\s*,\s*\[\s*\[\s*\[")


def geojson_vertices(text: str, stop: int) -> int:
    """At least how many vertices the Polygons and MultiPolygons of a GeoJSON text hold: the
    arrays opening on a number in each ``coordinates`` value of arrays three deep, polygon by
    polygon, counting to ``stop`` at most."""
    if _GEOJSON_UNSURE.search(text):
        return 0
    n = 0
    for member in _GEOJSON_RINGS.finditer(text):
        pos = member.end()
        while True:
            end = _GEOJSON_POLYGON_END.search(text, pos)
            if end is None:
                return n
            for _ in _GEOJSON_VERTEX.finditer(text, pos, end.start()):
                n += 1
                if n >= stop:
                    return n
            pos = end.end()
            following = _GEOJSON_NEXT_POLYGON.match(text, pos)
            if following is None:
                break
            pos = following.start()
    return n
