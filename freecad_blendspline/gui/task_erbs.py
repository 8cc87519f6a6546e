"""Task panel of the ERBS curve and ERBS surface features (base.FeatureTaskPanel: live preview, OK, Cancel).

Fields: the knots (number of local curves; a surface: in u and in v), the local Bezier degree(s), the
B-function (ERB with gamma, mu, alpha, beta; Beta or Rational with its order), the certified Tolerance of
the NURBS the ERBS is shown as, and its highest degree.  Explicit knot lists (KnotList, KnotListU/V) and the
Points mode stay in the property view.  A failed recompute (e.g. mu outside (0, 1), a tolerance the
conversion cannot meet) shows the kernel's reason in the panel and the Report view and keeps the panel open.
"""

from __future__ import annotations

from typing import Any

from .base import FeatureTaskPanel
from .features import BFUNCTION_KINDS, feature_kind

__all__ = ["ErbsTaskPanel", "ACTIVE"]

#: the panel currently shown (for scripts and tests that drive it), or None
ACTIVE: "ErbsTaskPanel | None" = None

_ERB = ("ErbGamma", "ErbMu", "ErbAlpha", "ErbBeta")
_KNOTS = {"ErbsCurve": (("NumberOfKnots", "Knots:", 0, 500, "Number of local curves, equally spaced (Points mode: "
                         "0 = one per point; explicit knots: KnotList in the property view)"),
                        ("LocalDegree", "Local degree:", 1, 15, "Degree of the local Bezier curves")),
          "ErbsSurface": (("KnotsU", "Knots u:", 2, 200, "Number of local curves in u (KnotListU: explicit)"),
                          ("KnotsV", "Knots v:", 2, 200, "Number of local curves in v (KnotListV: explicit)"),
                          ("LocalDegreeU", "Local degree u:", 1, 15, "Degree in u of the local Bezier patches"),
                          ("LocalDegreeV", "Local degree v:", 1, 15, "Degree in v of the local Bezier patches"))}
_DEFAULTS = {"NumberOfKnots": 6, "LocalDegree": 3, "KnotsU": 4, "KnotsV": 2, "LocalDegreeU": 3, "LocalDegreeV": 3,
             "BFunction": "ERB", "ErbGamma": 1.0, "ErbMu": 0.5, "ErbAlpha": 1.0, "ErbBeta": 1.0, "BOrder": 2,
             "MaxDegree": 11}
_TOLERANCE = {"ErbsCurve": 1e-6, "ErbsSurface": 1e-4}


class ErbsTaskPanel(FeatureTaskPanel):
    """Panel for a new ERBS feature of ``kind`` ("ErbsCurve" / "ErbsSurface") from ``source`` = (object,
    "EdgeN" / "FaceN"), or for editing ``feature``."""

    def __init__(self, kind: str | None = None, source=None, feature=None):
        from PySide import QtGui

        self.kind = feature_kind(feature) if feature is not None else kind
        if self.kind not in _KNOTS:
            raise ValueError(f"ErbsTaskPanel: kind must be ErbsCurve or ErbsSurface, got {self.kind!r}")
        self.TITLE = "ERBS curve" if self.kind == "ErbsCurve" else "ERBS surface"
        self.ICON = f"BlendSpline{self.kind}.svg"
        self.FAILURE = f"{self.TITLE} failed"
        self.PROPS = tuple(p for p, *_ in _KNOTS[self.kind]) + ("BFunction",) + _ERB + ("BOrder", "Tolerance",
                                                                                      "MaxDegree")
        super().__init__(feature)
        self.source = source
        value = (lambda k: getattr(feature, k)) if feature is not None else (
            lambda k: _TOLERANCE[self.kind] if k == "Tolerance" else _DEFAULTS[k])
        if feature is not None:
            src = feature.Edge if self.kind == "ErbsCurve" else feature.Face
            what = (f"{src[0].Label}.{src[1][0]}" if src and src[0] is not None and src[1] else
                    f"{len(feature.Points)} points")
        else:
            what = f"{source[0].Label}.{source[1]}"
        self.layout.addRow("Source:", QtGui.QLabel(what))
        self.spins: dict[str, Any] = {}
        for prop, label, lo, hi, tip in _KNOTS[self.kind]:
            self.spins[prop] = self._spin(label, lo, hi, value(prop), tip)
        self.bfunction = QtGui.QComboBox()
        self.bfunction.addItems(BFUNCTION_KINDS)
        self.bfunction.setCurrentIndex(BFUNCTION_KINDS.index(value("BFunction")))
        self.bfunction.setToolTip("ERB: expo-rational, C-infinity (certified approximate NURBS); Beta / Rational of "
                                  "order S: exact NURBS")
        self.layout.addRow("B-function:", self.bfunction)
        self.erb = {k: self.line(f"ERB {k[3:].lower()}:", f"{value(k):g}") for k in _ERB}
        self.erb["ErbMu"].setToolTip("Balance mu, in the open interval (0, 1)")
        self.spins["BOrder"] = self._spin("Order S:", 0, 12, value("BOrder"),
                                          "Order of the Beta / Rational B-function (flat to order S)")
        self.tolerance = self.line("Tolerance:", f"{value('Tolerance'):g}",
                                   "Certified tolerance of the NURBS the ERBS is shown as")
        self.spins["MaxDegree"] = self._spin("Max degree:", 1, 25, value("MaxDegree"), "Highest degree of the NURBS")
        self.bfunction.currentIndexChanged.connect(self._enable)
        self._enable()
        self.add_preview(list(self.spins.values()) + [self.bfunction, self.tolerance] + list(self.erb.values()))

    def _spin(self, label, lo, hi, value, tip):
        from PySide import QtGui

        w = QtGui.QSpinBox()
        w.setRange(lo, hi)
        w.setValue(int(value))
        w.setToolTip(tip)
        self.layout.addRow(label, w)
        return w

    def _enable(self, *args) -> None:
        erb = BFUNCTION_KINDS[self.bfunction.currentIndex()] == "ERB"
        for w in self.erb.values():
            w.setEnabled(erb)
        self.spins["BOrder"].setEnabled(not erb)

    def _doc(self):
        return self.source[0].Document if self.source is not None else self.feature.Document

    def values(self) -> tuple[dict[str, Any], str | None]:
        kind = BFUNCTION_KINDS[self.bfunction.currentIndex()]
        checks = {"Tolerance": self.tolerance}
        if kind == "ERB":
            checks.update({"ERB gamma": self.erb["ErbGamma"], "ERB alpha": self.erb["ErbAlpha"],
                           "ERB beta": self.erb["ErbBeta"]})
        nums, bad = self.positive(checks)
        if bad:
            return {}, bad
        out: dict[str, Any] = {k: int(w.value()) for k, w in self.spins.items()}
        out["BFunction"] = kind
        out["Tolerance"] = nums["Tolerance"]
        for k, w in self.erb.items():
            try:
                out[k] = float(w.text())
            except ValueError:
                return {}, f"ERB {k[3:].lower()} must be a number, got {w.text()!r}"
        return out, None

    def make(self, props):
        from .features import make_erbs_curve, make_erbs_surface

        obj, sub = self.source
        build = make_erbs_curve if self.kind == "ErbsCurve" else make_erbs_surface
        return build((obj, sub), doc=obj.Document, **props)

    def summary(self, obj) -> str:
        exact = " (exact)" if obj.CertificateExact else ""
        return (f"NURBS: poles {list(obj.Poles)}, degree {list(obj.Degree)}; bound {obj.CertificateBound:.3g}, "
                f"measured {obj.CertificateMeasured:.3g}{exact}")
