<scene version="2.1.0">
    <!-- shipsim scene: the LCU 1610 landing craft as built (shipsim.ship.model, full load) and a flat sea. Frames: docs/conventions.md (earth z up,
         radar at the origin, line of sight along +x). Regenerate with `shipsim scene`. -->

    <!-- Sea water, ITU-R P.527-6 (double Debye with Meissner-Wentz salinity terms), 3 GHz, 20 degC, 35 psu:
         eps = 69.753 - j39.869; Sionna takes eps' and the effective conductivity
         sigma_eff = eps'' omega eps0 = 6.6541 S/m. -->
    <bsdf type="radio-material" id="sea_water">
        <float name="relative_permittivity" value="69.753034"/>
        <float name="conductivity" value="6.654086"/>
        <float name="thickness" value="10.0"/>
    </bsdf>
    <bsdf type="itu-radio-material" id="hull_metal">
        <string name="type" value="metal"/>
        <float name="thickness" value="0.01"/>
    </bsdf>

    <shape type="ply" id="mesh-sea">
        <string name="filename" value="meshes/sea.ply"/>
        <boolean name="face_normals" value="true"/>
        <ref id="sea_water" name="bsdf"/>
    </shape>

    <shape type="ply" id="mesh-ship">
        <string name="filename" value="meshes/lcu1610.ply"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <translate x="5000" y="0" z="0"/>
        </transform>
        <ref id="hull_metal" name="bsdf"/>
    </shape>
</scene>
