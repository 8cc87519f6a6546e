<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>BlendSpline</name>
  <description>Rolling-ball and corner blends between planes, spheres, cylinders, cones and tori as exact or certified rational NURBS, and ERBS (expo-rational B-spline) to NURBS conversion with a certified error bound, on OpenCascade.</description>
  <version>0.1.0</version>
  <date>2026-12-14</date>
  <maintainer email="dev@freecad-blendspline.invalid">freecad-blendspline developers</maintainer>
  <license file="LICENSE">LGPL-2.1-or-later</license>
  <url type="repository" branch="main">https://github.com/freecad-blendspline/freecad-blendspline</url>
  <url type="documentation">https://github.com/freecad-blendspline/freecad-blendspline/blob/main/README.md</url>
  <icon>resources/icons/BlendSplineWorkbench.svg</icon>

  <content>
    <workbench>
      <name>BlendSpline</name>
      <classname>BlendSplineWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>resources/icons/BlendSplineWorkbench.svg</icon>
      <freecadmin>0.20</freecadmin>
      <depend type="python">numpy</depend>
      <depend type="python">scipy</depend>
      <tag>fillet</tag>
      <tag>blend</tag>
      <tag>NURBS</tag>
      <tag>ERBS</tag>
      <tag>surfaces</tag>
    </workbench>
  </content>
</package>
