<scene version="3.0.0">
    <!-- A scene fragment: its children join this scene. -->
    <include filename="sub/materials.xml"/>
    <shape type="sphere">
        <!-- A single object: it becomes this shape's child. -->
        <include filename="sub/gold.xml" name="bsdf"/>
    </shape>
    <shape type="sphere">
        <ref id="green"/>
    </shape>
</scene>
