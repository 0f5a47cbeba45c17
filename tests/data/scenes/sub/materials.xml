<scene version="3.0.0">
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.1 0.7 0.1"/>
    </bsdf>
    <texture type="bitmap" id="local_tex">
        <!-- relative to this file's folder -->
        <string name="filename" value="local.txt"/>
    </texture>
</scene>
