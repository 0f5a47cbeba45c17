<bsdf version="3.0.0" type="diffuse" id="gold">
    <ref name="reflectance" id="local_tex"/>
</bsdf>
